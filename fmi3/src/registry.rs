//! This layer's live instances and FMU states ([`fmi_registry`]: what is
//! recognised and how), with the FMI 3.0 types: a component is the address
//! of a registry slot, an FMU-state handle a token of the state table.

use super::Model;
use super::fmu_state::FmuState;
use super::instance::Instance;
use super::types::{fmi3Instance, fmi3InstanceEnvironment, fmi3LogMessageCallback, fmi3Status};
pub use fmi_registry::{Held, Refusal, Registry, SLOTS, Slot, is_token};
use fmi_registry::{ModelStates, StateWords, States};

static STATES: States = States::new();
static WORDS: StateWords = StateWords { handle: "FMUState", c_type: "fmi3FMUState" };

/// A model with its own instance slots: [`export_fmi3!`](crate::export_fmi3)
/// implements it (through [`fmi3_registry!`](crate::fmi3_registry)). A
/// registry holds instances of its one model only, so a component is
/// checked by its address alone.
pub trait Registered: Model {
    /// The model's instance slots, a static.
    fn registry() -> &'static Registry;
}

/// Implement [`Registered`] for a model type: one static registry for it.
#[macro_export]
macro_rules! fmi3_registry {
    ($model:ty) => {
        impl $crate::registry::Registered for $model {
            fn registry() -> &'static $crate::registry::Registry {
                static REGISTRY: $crate::registry::Registry = $crate::registry::Registry::new();
                &REGISTRY
            }
        }
    };
}

/// The slot that `c` names among the instances of `M`, by address
/// arithmetic only (nothing of `c` is read).
pub fn slot_of<M: Registered>(c: fmi3Instance) -> Option<&'static Slot> {
    M::registry().slot_of(c)
}

/// The FMI 3.0 side of a slot.
pub trait SlotExt {
    /// Take the instance for one call, or the reason why not (nothing logged: see [`refused`]).
    fn try_hold<M: Model>(&'static self) -> Result<Held, Refusal>;
    /// The instance of the slot, for the duration of a call that holds it.
    ///
    /// # Safety
    /// `held` must come from [`SlotExt::try_hold::<M>`] on this slot; the
    /// reference must not outlive [`Slot::release`].
    unsafe fn instance<'a, M: Model>(&self, held: &Held) -> &'a mut Instance<M>;
    /// Log "instance in use by another call" through the master's logger
    /// kept in the slot (the instance itself belongs to the call in progress).
    fn log_in_use(&self, func: &str);
}

impl SlotExt for Slot {
    fn try_hold<M: Model>(&'static self) -> Result<Held, Refusal> {
        self.try_enter()
    }

    unsafe fn instance<'a, M: Model>(&self, held: &Held) -> &'a mut Instance<M> {
        // SAFETY: taken out of the slot by this call; the slot is in M's registry (`slot_of::<M>`).
        unsafe { &mut *held.ptr().cast::<Instance<M>>() }
    }

    fn log_in_use(&self, func: &str) {
        let (logger, env) = self.logger();
        // SAFETY: stored from the importer's fmi3LogMessageCallback at instantiation (0 is None).
        let Some(cb) = (unsafe { std::mem::transmute::<usize, fmi3LogMessageCallback>(logger) }) else { return };
        let mut buf = [0; 65];
        let name = self.name(&mut buf).to_string_lossy();
        let msg = super::logger::c_string(&format!("[{name}] {func}: instance in use by another call (refused)"));
        // SAFETY: the importer's callback with its own environment and two C strings.
        unsafe { cb(env, fmi3Status::fmi3Error, c"logStatusError".as_ptr(), msg.as_ptr()) }
    }
}

/// A call refused before it could hold its instance: fmi3Error, logged
/// (through the slot's logger) if the instance is in use.
pub fn refused(slot: &Slot, func: &str, refusal: Refusal) -> fmi3Status {
    if refusal == Refusal::InUse {
        slot.log_in_use(func);
    }
    fmi3Status::fmi3Error
}

/// Register a new instance: the component for it, or the instance back if
/// every slot is taken.
pub fn register<M: Registered>(
    inst: Box<Instance<M>>,
    logger: fmi3LogMessageCallback,
    env: fmi3InstanceEnvironment,
    name: &str,
) -> Result<fmi3Instance, Box<Instance<M>>> {
    let p = Box::into_raw(inst);
    let logger = logger.map_or(0, |f| f as usize);
    match M::registry().register(p.cast(), logger, env, name) {
        Some((id, c)) => {
            // SAFETY: registered but not yet handed out: no call can hold it,
            // and this write happens before the component is returned.
            unsafe { (*p).id = id };
            Ok(c)
        }
        // SAFETY: from Box::into_raw above, not registered.
        None => Err(unsafe { Box::from_raw(p) }),
    }
}

/// Unregister and return the instance of a held slot (fmi3FreeInstance).
///
/// # Safety
/// `held` must come from [`SlotExt::try_hold::<M>`] on `slot`.
pub unsafe fn unregister<M: Model>(slot: &'static Slot, held: Held) -> Box<Instance<M>> {
    // SAFETY: created by Box::into_raw in `register`, taken out of the slot by `held`.
    unsafe { Box::from_raw(slot.unregister(held).cast::<Instance<M>>()) }
}

/// The FMU states of model `M` in this layer's table.
pub fn states<M: Model>() -> ModelStates<M, FmuState<M>> {
    // SAFETY: this layer stores every state of M as a FmuState<M>.
    unsafe { ModelStates::new(&STATES, &WORDS) }
}
