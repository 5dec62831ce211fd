//! Logging through the master's callback, which the version passes each
//! message to as data ([`Version::emit`]), never as a format string.

use crate::{Log, Severity, Status, Version};
use std::ffi::{CStr, CString, c_void};

/// The category each status is logged under (declared in every model's XML).
pub const fn category_of(status: Status) -> &'static CStr {
    match status {
        Status::Ok => c"logEvents",
        Status::Warning => c"logStatusWarning",
        Status::Discard => c"logStatusDiscard",
        Status::Error => c"logStatusError",
        Status::Fatal => c"logStatusFatal",
    }
}

/// Turn any text into a C string, replacing interior NULs.
pub fn c_string(text: &str) -> CString {
    CString::new(text.replace('\0', "\u{FFFD}")).unwrap_or_default()
}

type Emit = unsafe fn(usize, *mut c_void, &CStr, Status, &CStr, &str);

/// The master's logger plus the per-category switches.
#[derive(Debug)]
pub struct Logger {
    emit: Emit,
    /// The master's callback as a function pointer (0: none).
    callback: usize,
    env: *mut c_void,
    instance_name: CString,
    categories: &'static [&'static str],
    enabled: Vec<bool>,
}

impl Logger {
    /// A logger for one instance, `callback` a function pointer of version
    /// `V`'s logger type (0: none). With `logging_on` every category is
    /// enabled; otherwise warnings, errors and fatal errors still are.
    pub fn new<V: Version>(
        callback: usize,
        env: *mut c_void,
        instance_name: &str,
        categories: &'static [&'static str],
        logging_on: bool,
    ) -> Self {
        let enabled = categories
            .iter()
            .map(|c| logging_on || matches!(*c, "logStatusWarning" | "logStatusError" | "logStatusFatal"))
            .collect();
        Self { emit: V::emit, callback, env, instance_name: c_string(instance_name), categories, enabled }
    }

    /// The master's callback and environment.
    pub fn callback(&self) -> (usize, *mut c_void) {
        (self.callback, self.env)
    }

    /// Whether messages with this status would reach the master.
    pub fn enabled(&self, status: Status) -> bool {
        let cat = category_of(status).to_bytes();
        self.callback != 0 && self.categories.iter().position(|c| c.as_bytes() == cat).is_none_or(|i| self.enabled[i])
    }

    /// SetDebugLogging: with no categories switch all; otherwise the named
    /// ones. An unknown name changes nothing and is reported.
    pub fn set_debug_logging(&mut self, on: bool, names: &[&str]) -> Result<(), String> {
        if names.is_empty() {
            self.enabled.iter_mut().for_each(|e| *e = on);
            return Ok(());
        }
        let mut idx = Vec::with_capacity(names.len());
        for n in names {
            match self.categories.iter().position(|c| c == n) {
                Some(i) => idx.push(i),
                None => {
                    return Err(format!("unknown log category '{n}' (declared: {})", self.categories.join(", ")));
                }
            }
        }
        idx.into_iter().for_each(|i| self.enabled[i] = on);
        Ok(())
    }

    /// Log `message` if its category is enabled.
    pub fn log(&self, status: Status, message: &str) {
        if self.enabled(status) {
            // SAFETY: `emit` is the version's that the callback was registered with.
            unsafe { (self.emit)(self.callback, self.env, &self.instance_name, status, category_of(status), message) }
        }
    }

    /// Log a message built only if its category is enabled.
    pub fn log_with(&self, status: Status, message: impl FnOnce() -> String) {
        if self.enabled(status) {
            self.log(status, &message());
        }
    }
}

/// The status a model's severity is logged with.
pub const fn status_of(severity: Severity) -> Status {
    match severity {
        Severity::Info => Status::Ok,
        Severity::Warning => Status::Warning,
        Severity::Discard => Status::Discard,
        Severity::Error => Status::Error,
        Severity::Fatal => Status::Fatal,
    }
}

impl Log for Logger {
    fn enabled(&self, severity: Severity) -> bool {
        Logger::enabled(self, status_of(severity))
    }
    fn log(&self, severity: Severity, message: &str) {
        Logger::log(self, status_of(severity), message)
    }
}
