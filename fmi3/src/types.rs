//! The C types of the FMI 3.0 API, in the order of fmi3PlatformTypes.h and
//! fmi3FunctionTypes.h.
#![allow(non_camel_case_types, non_snake_case)]

use std::ffi::{c_char, c_void};

/// fmi3Float32.
pub type fmi3Float32 = f32;
/// fmi3Float64.
pub type fmi3Float64 = f64;
/// fmi3Int8.
pub type fmi3Int8 = i8;
/// fmi3UInt8.
pub type fmi3UInt8 = u8;
/// fmi3Int16.
pub type fmi3Int16 = i16;
/// fmi3UInt16.
pub type fmi3UInt16 = u16;
/// fmi3Int32.
pub type fmi3Int32 = i32;
/// fmi3UInt32.
pub type fmi3UInt32 = u32;
/// fmi3Int64.
pub type fmi3Int64 = i64;
/// fmi3UInt64.
pub type fmi3UInt64 = u64;
/// fmi3Boolean: C `bool`, taken as a byte so that any value the importer
/// passes is defined (non-zero is true).
pub type fmi3Boolean = u8;
/// fmi3True.
pub const FMI3_TRUE: fmi3Boolean = 1;
/// fmi3False.
pub const FMI3_FALSE: fmi3Boolean = 0;

/// The fmi3Boolean for a Rust bool.
pub const fn boolean(b: bool) -> fmi3Boolean {
    if b { FMI3_TRUE } else { FMI3_FALSE }
}

/// fmi3Char.
pub type fmi3Char = c_char;
/// fmi3String.
pub type fmi3String = *const fmi3Char;
/// fmi3Byte.
pub type fmi3Byte = u8;
/// fmi3Binary.
pub type fmi3Binary = *const fmi3Byte;
/// fmi3Clock (as a byte, like fmi3Boolean).
pub type fmi3Clock = u8;

/// fmi3Instance: the instance pointer handed to the importer.
pub type fmi3Instance = *mut c_void;
/// fmi3InstanceEnvironment: the importer's pointer passed back to callbacks.
pub type fmi3InstanceEnvironment = *mut c_void;
/// fmi3FMUState: an opaque saved state.
pub type fmi3FMUState = *mut c_void;
/// fmi3ValueReference.
pub type fmi3ValueReference = u32;

fmi_core::c_status! {
    /// fmi3Status.
    fmi3Status { fmi3OK, fmi3Warning, fmi3Discard, fmi3Error, fmi3Fatal }
}

/// fmi3DependencyKind.
pub type fmi3DependencyKind = i32;
/// fmi3IntervalQualifier.
pub type fmi3IntervalQualifier = i32;

/// The importer's logger: message as plain text (no format string in FMI 3.0).
pub type fmi3LogMessageCallback =
    Option<unsafe extern "C" fn(fmi3InstanceEnvironment, fmi3Status, fmi3String, fmi3String)>;

/// The importer's intermediate-update callback (Co-Simulation).
pub type fmi3IntermediateUpdateCallback = Option<
    unsafe extern "C" fn(
        fmi3InstanceEnvironment,
        fmi3Float64,
        fmi3Boolean,
        fmi3Boolean,
        fmi3Boolean,
        fmi3Boolean,
        *mut fmi3Boolean,
        *mut fmi3Float64,
    ),
>;

/// Scheduled Execution's clock-update callback (never called: not declared).
pub type fmi3ClockUpdateCallback = Option<unsafe extern "C" fn(fmi3InstanceEnvironment)>;
/// Scheduled Execution's preemption callbacks (never called: not declared).
pub type fmi3PreemptionCallback = Option<unsafe extern "C" fn()>;

/// The C `size_t`.
pub type size_t = usize;

// C's bool is one byte on every platform FMUs are built for.
const _: () = assert!(size_of::<fmi3Boolean>() == size_of::<bool>());
