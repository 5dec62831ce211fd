//! The live instances and live FMU states of each FMI version, so that a
//! master's mistakes (a freed, foreign or bogus pointer, two threads in one
//! instance, a state handle that is stale or passed where its address was
//! expected) are refused without ever reading memory the FMU does not own.
//! Each version keeps a [`Registry`] per model ([`Registered`]); one
//! [`States`] table holds the FMU states of every version, tagged by model
//! and version.
//!
//! **Instances.** A component (an `fmi2Component`, an `fmi3Instance`) is
//! the address of a [`Slot`] in a static array of its model and version; the slot points
//! to the boxed instance. A component is recognised by address arithmetic
//! alone (inside the array, on a slot boundary), so a foreign or bogus
//! pointer is refused without being read, and a freed instance's slot stays
//! readable (it is no longer live). Slots are handed out round-robin, so a
//! freed component is reused only after every other slot has been: until
//! then every call on it is refused. A call on a component whose slot
//! already holds a new instance reaches that instance (the pointer is all
//! the FMU sees; that case is indistinguishable).
//!
//! **One call at a time.** A call takes the instance pointer out of its
//! slot with one atomic swap (leaving null) and puts it back with one store
//! when it ends, so no two calls ever hold the same instance, on any thread.
//! A call that finds null is refused: [`Refusal::InUse`] if the slot is live
//! (another thread, or a callback re-entering), else [`Refusal::Unknown`].
//! The swap (acquire) and the store that ends a call (release) also order
//! one thread's calls before the next one's, whichever threads they come from.
//!
//! **FMU states.** A state handle is a token, never an address: a number in
//! a range no user-space pointer has, looked up in a table before use, and
//! never reused. So stale, foreign and bogus handles are always told apart
//! from live ones.
//!
//! The statics last as long as the library: the FMU is linked with
//! `-z nodelete` (`fmu_build::run`), so a master that dlcloses it with an
//! instance alive and loads it again (ecos does) finds it still registered.

use crate::fmu_state::Saved;
use crate::{Instance, Model, Status, Version};
use std::collections::HashMap;
use std::ffi::c_void;
use std::marker::PhantomData;
use std::ptr::NonNull;
use std::sync::atomic::{AtomicPtr, AtomicU8, AtomicU64, AtomicUsize, Ordering::*};
use std::sync::{Mutex, MutexGuard};

/// How many instances of one model and version can be alive at once in one
/// process.
pub const SLOTS: usize = 4096;
/// Bytes of the instance name kept in the slot, for the "in use" message.
const NAME: usize = 64;

/// Slot states.
const FREE: u8 = 0;
const CLAIMED: u8 = 1;
const LIVE: u8 = 2;

/// Instance ids, never reused (shared by the versions of one binary).
static NEXT_ID: AtomicU64 = AtomicU64::new(1);

/// FNV-1a of a version's magic and a model's GUID: the tag of the model's
/// FMU states in that version (never 0).
pub const fn tag_of(magic: &[u8], guid: &str) -> u32 {
    let mut h: u32 = 0x811c_9dc5;
    let mut i = 0;
    while i < magic.len() + guid.len() {
        let b = if i < magic.len() { magic[i] } else { guid.as_bytes()[i - magic.len()] };
        h = (h ^ b as u32).wrapping_mul(0x0100_0193);
        i += 1;
    }
    if h == 0 { 1 } else { h }
}

/// One entry of the instance registry (a power of two in size, so a
/// component is checked with a mask; two cache lines, so instances used by
/// different threads share no line).
#[repr(C, align(128))]
pub struct Slot {
    /// The instance; null while a call holds it, or when the slot is not live.
    inst: AtomicPtr<c_void>,
    /// FREE, CLAIMED (being registered) or LIVE.
    state: AtomicU8,
    /// The instance's id (the owner of its FMU states).
    id: AtomicU64,
    /// The master's logger (a function pointer, 0 if none) and environment,
    /// for refusals that cannot touch the instance.
    logger: AtomicUsize,
    env: AtomicPtr<c_void>,
    name: [AtomicU8; NAME],
}

impl Slot {
    const fn new() -> Self {
        Self {
            inst: AtomicPtr::new(std::ptr::null_mut()),
            state: AtomicU8::new(FREE),
            id: AtomicU64::new(0),
            logger: AtomicUsize::new(0),
            env: AtomicPtr::new(std::ptr::null_mut()),
            name: [const { AtomicU8::new(0) }; NAME],
        }
    }
}

/// Why a call cannot have its instance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Refusal {
    /// Not a component of this FMU (never was, or freed, or of another model).
    Unknown,
    /// Another call (another thread, or a callback re-entering) holds it.
    InUse,
}

/// Exclusive access to a slot's instance for one call: the instance
/// pointer, taken out of the slot. Give it back with [`Slot::release`] or
/// [`Slot::unregister`].
#[must_use]
pub struct Held(NonNull<c_void>);

impl Held {
    /// The instance (as registered).
    pub fn ptr(&self) -> *mut c_void {
        self.0.as_ptr()
    }
}

impl Slot {
    /// Take the instance for one call.
    pub fn try_enter(&self) -> Result<Held, Refusal> {
        match NonNull::new(self.inst.swap(std::ptr::null_mut(), Acquire)) {
            Some(p) => Ok(Held(p)),
            None if self.state.load(Acquire) == LIVE => Err(Refusal::InUse),
            None => Err(Refusal::Unknown),
        }
    }

    /// End a call that holds the slot: the instance goes back.
    pub fn release(&self, held: Held) {
        self.inst.store(held.ptr(), Release);
    }

    /// The instance id (owner of FMU states).
    pub fn instance_id(&self) -> u64 {
        self.id.load(Relaxed)
    }

    /// The master's logger as registered (0: none) and its environment.
    pub fn logger(&self) -> (usize, *mut c_void) {
        (self.logger.load(Acquire), self.env.load(Relaxed))
    }

    /// The instance name as registered (cut to 63 bytes), NUL-terminated in `buf`.
    pub fn name<'a>(&self, buf: &'a mut [u8; NAME + 1]) -> &'a std::ffi::CStr {
        for (n, b) in buf.iter_mut().zip(&self.name) {
            *n = b.load(Relaxed);
        }
        buf[NAME] = 0;
        std::ffi::CStr::from_bytes_until_nul(buf).unwrap_or(c"?")
    }

    /// Unregister the instance of a held slot (FreeInstance) and return it;
    /// the slot is free for a new instance. The pointer stays out of the
    /// slot, so every later call is refused.
    pub fn unregister(&self, held: Held) -> *mut c_void {
        self.logger.store(0, Relaxed);
        self.state.store(FREE, Release);
        held.ptr()
    }
}

/// The instance slots of one model in one version: each holds instances of
/// that one type only, so a component of another model (or version) is not
/// in its range.
pub struct Registry {
    slots: [Slot; SLOTS],
    /// Where the next instantiation starts looking for a free slot.
    cursor: AtomicUsize,
}

impl Default for Registry {
    fn default() -> Self {
        Self::new()
    }
}

impl Registry {
    /// An empty registry (for a `static`).
    pub const fn new() -> Self {
        Self { slots: [const { Slot::new() }; SLOTS], cursor: AtomicUsize::new(0) }
    }

    /// The slot that `c` names, by address arithmetic only (nothing of `c` is read).
    pub fn slot_of(&'static self, c: *mut c_void) -> Option<&'static Slot> {
        // In the array and on a slot boundary, as one mask test: the array's
        // size and the slot's are powers of two.
        const SPAN: usize = SLOTS * size_of::<Slot>();
        const OUTSIDE: usize = !(SPAN - 1) | (size_of::<Slot>() - 1);
        const { assert!(size_of::<Slot>().is_power_of_two() && SPAN.is_power_of_two()) };
        let offset = (c as usize).wrapping_sub(self.slots.as_ptr() as usize);
        if offset & OUTSIDE == 0 {
            // SAFETY: in bounds of the array, on an element boundary; the
            // array's provenance is exposed (`register`), so the address alone names it.
            Some(unsafe { &*std::ptr::with_exposed_provenance::<Slot>(c as usize) })
        } else {
            None
        }
    }

    /// Register a new instance `inst` (non-null):
    /// its id and its component, or None if every slot is taken.
    pub fn register(
        &'static self,
        inst: *mut c_void,
        logger: usize,
        env: *mut c_void,
        name: &str,
    ) -> Option<(u64, *mut c_void)> {
        if inst.is_null() {
            return None;
        }
        let start = self.cursor.load(Relaxed);
        for k in 0..SLOTS {
            let i = (start + k) % SLOTS;
            let slot = &self.slots[i];
            if slot.state.compare_exchange(FREE, CLAIMED, Acquire, Relaxed).is_err() {
                continue;
            }
            let id = NEXT_ID.fetch_add(1, Relaxed);
            slot.id.store(id, Relaxed);
            slot.logger.store(logger, Relaxed);
            slot.env.store(env, Relaxed);
            let bytes = name.as_bytes();
            for (j, b) in slot.name.iter().enumerate() {
                b.store(if j < NAME - 1 { bytes.get(j).copied().unwrap_or(0) } else { 0 }, Relaxed);
            }
            slot.state.store(LIVE, Release);
            slot.inst.store(inst, Release);
            self.cursor.store(i + 1, Relaxed);
            return Some((id, std::ptr::without_provenance_mut((slot as *const Slot).expose_provenance())));
        }
        None
    }
}

// ---------------------------------------------------------------------------
// FMU states
// ---------------------------------------------------------------------------

/// FMU-state tokens: `TOKEN_BASE | token_bits(n) << 4`, in the upper (kernel)
/// half of the address space, which no user-space pointer reaches.
const TOKEN_BASE: u64 = 0xFFFF_A000_0000_0000;
const TOKEN_MASK: u64 = 0xFFFF_F000_0000_0000;

/// Whether a pointer-sized value is in the range of FMU-state tokens
/// (live or not): such a value is never dereferenced.
pub fn is_token(p: usize) -> bool {
    p as u64 & TOKEN_MASK == TOKEN_BASE
}

struct Entry {
    owner: u64,
    tag: u32,
    /// A `Box<T>` of the state type of the model with this tag, as a raw pointer.
    state: *mut c_void,
}

struct Table {
    live: HashMap<u64, Entry>,
    next: u64,
}

/// The live FMU states of this FMU binary.
pub struct States(Mutex<Option<Table>>);

// SAFETY: the raw pointers are owned boxes, only touched with the mutex held.
unsafe impl Sync for States {}

impl Default for States {
    fn default() -> Self {
        Self::new()
    }
}

impl States {
    /// An empty table (for a `static`).
    pub const fn new() -> Self {
        Self(Mutex::new(None))
    }

    /// The table, locked (a poisoned lock is taken over: the table is only
    /// changed by single inserts and removes).
    pub fn lock(&'static self) -> StatesGuard {
        StatesGuard { table: self.0.lock().unwrap_or_else(|e| e.into_inner()), key: self as *const Self as u64 }
    }
}

/// The locked state table.
pub struct StatesGuard {
    table: MutexGuard<'static, Option<Table>>,
    /// The table's address: keys the tokens to this binary.
    key: u64,
}

impl Drop for StatesGuard {
    /// An empty table gives its memory back, so a process with every
    /// instance freed keeps no block of it.
    fn drop(&mut self) {
        if let Some(table) = self.table.as_mut()
            && table.live.is_empty()
            && table.live.capacity() > 0
        {
            table.live = HashMap::new();
        }
    }
}

impl StatesGuard {
    fn table(&mut self) -> &mut Table {
        self.table.get_or_insert_with(|| Table { live: HashMap::new(), next: 1 })
    }

    /// The 40 bits of the `n`-th token: a bijection of `n` (multiplication
    /// by an odd constant, then XOR) keyed by the address of the table, so
    /// two FMU binaries in one process (each with its own table) hand out
    /// different sequences and a state of one is not taken for one of the other.
    fn token_bits(&self, n: u64) -> u64 {
        const LOW40: u64 = (1 << 40) - 1;
        (n.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ self.key.rotate_right(4)) & LOW40
    }

    /// Add a state of the model with `tag`, owned by instance `owner`; its handle.
    pub fn insert<T>(&mut self, owner: u64, tag: u32, state: Box<T>) -> *mut c_void {
        let n = {
            let table = self.table();
            table.next += 1;
            table.next - 1
        };
        let token = TOKEN_BASE | (self.token_bits(n) << 4);
        self.table().live.insert(token, Entry { owner, tag, state: Box::into_raw(state).cast() });
        std::ptr::without_provenance_mut(token as usize)
    }

    /// Look a handle up (nothing of `s` is read): the live state, if `s` is
    /// one of the model with `tag`.
    ///
    /// # Safety
    /// `T` must be the type every state of that tag was inserted with.
    pub unsafe fn lookup<T>(&mut self, s: *mut c_void, tag: u32) -> Option<&mut T> {
        match self.table().live.get(&(s as usize as u64)) {
            // SAFETY: a live box of T (same model tag), guarded by the lock.
            Some(e) if e.tag == tag => Some(unsafe { &mut *e.state.cast::<T>() }),
            _ => None,
        }
    }

    /// Remove a live state of the model with `tag` and return it.
    ///
    /// # Safety
    /// As for [`StatesGuard::lookup`].
    pub unsafe fn remove<T>(&mut self, s: *mut c_void, tag: u32) -> Option<Box<T>> {
        let key = s as usize as u64;
        let table = self.table();
        match table.live.get(&key) {
            Some(e) if e.tag == tag => {
                let e = table.live.remove(&key)?;
                // SAFETY: created by Box::into_raw in `insert` for this type.
                Some(unsafe { Box::from_raw(e.state.cast::<T>()) })
            }
            _ => None,
        }
    }

    /// Remove every state of instance `owner` (FreeInstance); how many.
    ///
    /// # Safety
    /// `T` must be the type the states of `owner` were inserted with.
    pub unsafe fn remove_all<T>(&mut self, owner: u64) -> usize {
        let table = self.table();
        let keys: Vec<u64> = table.live.iter().filter(|(_, e)| e.owner == owner).map(|(k, _)| *k).collect();
        for k in &keys {
            if let Some(e) = table.live.remove(k) {
                // SAFETY: created by Box::into_raw in `insert` for this type (same owner).
                drop(unsafe { Box::from_raw(e.state.cast::<T>()) });
            }
        }
        keys.len()
    }
}

/// A model with its own instance slots for version `V`: the version's
/// export table implements it. A registry holds instances of its one model
/// only, so a component is checked by its address alone.
pub trait Registered<V>: Model {
    /// The model's instance slots, a static.
    fn registry() -> &'static Registry;
}

/// Implement [`Registered`] for a model type and a version: one static registry.
#[macro_export]
macro_rules! registered {
    ($version:ty, $model:ty) => {
        impl $crate::Registered<$version> for $model {
            fn registry() -> &'static $crate::registry::Registry {
                static REGISTRY: $crate::registry::Registry = $crate::registry::Registry::new();
                &REGISTRY
            }
        }
    };
}

/// The instance of a held slot, for the duration of the call that holds it.
///
/// # Safety
/// `held` must come from [`Slot::try_enter`] on a slot of `M`'s registry;
/// the reference must not outlive [`Slot::release`].
pub unsafe fn instance<'a, M: Model>(held: &Held) -> &'a mut Instance<M> {
    // SAFETY: registered by `register::<_, M>`, taken out of the slot by this call.
    unsafe { &mut *held.ptr().cast::<Instance<M>>() }
}

/// A call refused before it could hold its instance: Error, logged through
/// the slot's logger if the instance is in use (the instance itself belongs
/// to the call in progress).
pub fn refused<V: Version>(slot: &Slot, func: &str, refusal: Refusal) -> Status {
    let (logger, env) = slot.logger();
    if refusal == Refusal::InUse && logger != 0 {
        let mut buf = [0; NAME + 1];
        let msg = format!("{func}: instance in use by another call (refused)");
        // SAFETY: stored from the master's callback of this version at instantiation.
        unsafe { V::emit(logger, env, slot.name(&mut buf), Status::Error, c"logStatusError", &msg) };
    }
    Status::Error
}

/// Register a new instance: the component for it, or the instance back if
/// every slot is taken.
pub fn register<V, M: Registered<V>>(inst: Box<Instance<M>>, name: &str) -> Result<*mut c_void, Box<Instance<M>>> {
    let (logger, env) = inst.logger.callback();
    let p = Box::into_raw(inst);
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

/// Unregister and return the instance of a held slot (FreeInstance).
///
/// # Safety
/// `held` must come from [`Slot::try_enter`] on `slot`, a slot of `M`'s registry.
pub unsafe fn unregister<M: Model>(slot: &'static Slot, held: Held) -> Box<Instance<M>> {
    // SAFETY: created by Box::into_raw in `register`, taken out of the slot by `held`.
    unsafe { Box::from_raw(slot.unregister(held).cast::<Instance<M>>()) }
}

/// The FMU states of model `M` in version `V`'s table, all of type
/// `Saved<M::Snapshot>`: the checks and messages of the FMU-state
/// functions. Any live instance of the FMU may use any live state of it; a
/// state is owned by (freed with) the instance that created it.
pub struct ModelStates<V, M>(PhantomData<fn() -> (V, M)>);

/// The FMU states of model `M` in version `V`'s table.
pub fn states<V: Version, M: Model>() -> ModelStates<V, M> {
    ModelStates(PhantomData)
}

type Of<M> = Saved<<M as Model>::Snapshot>;

/// The FMU states of every model and version of this binary.
static STATES: States = States::new();

impl<V: Version, M: Model> ModelStates<V, M> {
    /// The tag of `M`'s states of version `V` in the table: every state of
    /// this tag is an `Of<M>`.
    const TAG: u32 = tag_of(V::TOKEN.1, M::GUID);

    /// Why a handle is not a live state (it was looked up, not read).
    pub fn unknown(&self, s: *mut c_void) -> String {
        format!("{} {s:p} is not a live state of this FMU (freed, of another FMU, or never created)", V::HANDLE.0)
    }

    /// The master's state handle pointer as a place to read and write,
    /// refused if NULL, if it is itself a state handle (the handle passed
    /// where its address is expected), or if it cannot be an address of
    /// the master's (below 64 KiB or misaligned).
    ///
    /// # Safety
    /// Otherwise `s` must point to a writable handle.
    pub unsafe fn place<'a>(&self, s: *mut *mut c_void) -> Result<&'a mut *mut c_void, String> {
        let (p, (handle, c_type)) = (s as usize, V::HANDLE);
        if s.is_null() {
            return Err(format!("{handle}* is NULL"));
        }
        if is_token(p) {
            let mut table = STATES.lock();
            // SAFETY: every state of the tag is an Of<M>; the handle is a key, never read.
            let live = unsafe { table.lookup::<Of<M>>(s.cast(), Self::TAG) }.is_some();
            let what = if live { "a live FMU state" } else { "a freed FMU state" };
            return Err(format!(
                "{handle}* {s:p} is {what} itself, not the address of an {c_type} variable (nothing done)"
            ));
        }
        if p < 0x1_0000 || p % align_of::<*mut c_void>() != 0 {
            return Err(format!("{handle}* {s:p} is not a valid address"));
        }
        // SAFETY: the caller's contract for any other value.
        Ok(unsafe { &mut *s })
    }

    /// Store `state` in `*slot`: a new state owned by instance `owner` if
    /// NULL, else the live state overwritten.
    pub fn store(&self, owner: u64, slot: &mut *mut c_void, state: Of<M>) -> Result<(), String> {
        let mut table = STATES.lock();
        if slot.is_null() {
            *slot = table.insert(owner, Self::TAG, Box::new(state));
            return Ok(());
        }
        // SAFETY: every state of the tag is an Of<M>.
        match unsafe { table.lookup::<Of<M>>(*slot, Self::TAG) } {
            Some(live) => {
                *live = state;
                Ok(())
            }
            None => Err(self.unknown(*slot)),
        }
    }

    /// Run `f` on the live state `s`, with the table locked so that no
    /// other thread frees it meanwhile.
    #[allow(clippy::not_unsafe_ptr_arg_deref, reason = "the handle is a key of the table, never dereferenced")]
    pub fn with<R>(&self, s: *mut c_void, f: impl FnOnce(&Of<M>) -> Result<R, String>) -> Result<R, String> {
        if s.is_null() {
            return Err(format!("{} is NULL", V::HANDLE.0));
        }
        let mut table = STATES.lock();
        // SAFETY: every state of the tag is an Of<M>.
        match unsafe { table.lookup::<Of<M>>(s, Self::TAG) } {
            Some(live) => f(live),
            None => Err(self.unknown(s)),
        }
    }

    /// FreeFMUState with the master's `s`: the live state `*s` freed and
    /// `*s` set to NULL (NULL: nothing to do); `Ok(None)`. A live state
    /// passed itself instead of its address (fmusim 0.0.39 does) is freed
    /// too: `Ok(Some(warning))`, the warning naming the mistake. A state
    /// freed before is refused either way.
    ///
    /// # Safety
    /// As for [`ModelStates::place`].
    pub unsafe fn free_at(&self, s: *mut *mut c_void) -> Result<Option<String>, String> {
        // SAFETY: every state of the tag is an Of<M>; the handle is a key, never read.
        if is_token(s as usize) && unsafe { STATES.lock().remove::<Of<M>>(s.cast(), Self::TAG) }.is_some() {
            let (handle, c_type) = V::HANDLE;
            return Ok(Some(format!(
                "{handle}* {s:p} is a live FMU state itself, not the address of an {c_type} variable: freed (the master cannot set its copy to NULL)"
            )));
        }
        // SAFETY: the caller's contract.
        let slot = unsafe { self.place(s) }?;
        if slot.is_null() {
            return Ok(None);
        }
        // SAFETY: every state of the tag is an Of<M>.
        match unsafe { STATES.lock().remove::<Of<M>>(*slot, Self::TAG) } {
            Some(_) => {
                *slot = std::ptr::null_mut();
                Ok(None)
            }
            None => Err(self.unknown(*slot)),
        }
    }

    /// Free every state of instance `owner` (FreeInstance); how many.
    pub fn free_all(&self, owner: u64) -> usize {
        // SAFETY: an instance of M owns states of M only, all Of<M>.
        unsafe { STATES.lock().remove_all::<Of<M>>(owner) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    static REG: Registry = Registry::new();
    static STATES: States = States::new();

    #[test]
    fn slots_are_found_by_address_only() {
        let first = (&REG.slots[0] as *const Slot).cast_mut().cast::<c_void>();
        assert!(REG.slot_of(first).is_some());
        assert!(REG.slot_of(first.wrapping_byte_add(size_of::<Slot>() * (SLOTS - 1))).is_some());
        assert!(REG.slot_of(first.wrapping_byte_add(size_of::<Slot>() * SLOTS)).is_none());
        assert!(REG.slot_of(first.wrapping_byte_add(8)).is_none());
        assert!(REG.slot_of(first.wrapping_byte_sub(size_of::<Slot>())).is_none());
        assert!(REG.slot_of(std::ptr::null_mut()).is_none());
        assert!(REG.slot_of(std::ptr::without_provenance_mut(1)).is_none());
    }

    /// A registered slot of `REG` with a fresh instance.
    fn live_slot(name: &str) -> (&'static Slot, *mut c_void) {
        let p = Box::into_raw(Box::new(0u64)).cast::<c_void>();
        let (_, c) = REG.register(p, 0, std::ptr::null_mut(), name).unwrap();
        (REG.slot_of(c).unwrap(), p)
    }

    fn free(slot: &'static Slot) {
        let held = slot.try_enter().unwrap();
        // SAFETY: boxed in `live_slot`.
        drop(unsafe { Box::from_raw(slot.unregister(held).cast::<u64>()) });
    }

    /// Two threads hammer one instance for a while with a non-atomic
    /// read-modify-write inside each held call: a lost update means two
    /// calls held it at once.
    #[test]
    fn two_threads_never_hold_one_instance_at_once() {
        let (slot, p) = live_slot("race");
        let counter = p as usize;
        let entered = AtomicU64::new(0);
        // Each thread's entries: both run until each has entered often (at
        // least 150 ms, at most 20 s), so a loaded machine that deschedules
        // one thread for a while does not end the race before it took part.
        let counts = [AtomicU64::new(0), AtomicU64::new(0)];
        let start = std::sync::Barrier::new(2);
        let per_thread: Vec<u64> = std::thread::scope(|s| {
            let threads: Vec<_> = (0..2)
                .map(|i| {
                    let (entered, counts, start) = (&entered, &counts, &start);
                    s.spawn(move || {
                        let mut mine = 0;
                        start.wait();
                        let t0 = std::time::Instant::now();
                        let racing = || {
                            let dt = t0.elapsed();
                            dt < std::time::Duration::from_millis(150)
                                || (counts.iter().any(|c| c.load(Relaxed) <= 100)
                                    && dt < std::time::Duration::from_secs(20))
                        };
                        while racing() {
                            let Ok(held) = slot.try_enter() else { continue };
                            let c = std::ptr::with_exposed_provenance_mut::<u64>(counter);
                            // SAFETY: the held instance is this call's alone (what is tested).
                            unsafe {
                                let n = c.read_volatile();
                                // A window for the other thread to enter, if it could.
                                for _ in 0..300 {
                                    std::hint::spin_loop();
                                }
                                c.write_volatile(n + 1);
                            }
                            mine += 1;
                            entered.fetch_add(1, Relaxed);
                            counts[i].fetch_add(1, Relaxed);
                            slot.release(held);
                        }
                        mine
                    })
                })
                .collect();
            threads.into_iter().map(|t| t.join().unwrap()).collect()
        });
        let held = slot.try_enter().unwrap();
        // SAFETY: held by this thread alone now.
        let count = unsafe { *held.ptr().cast::<u64>() };
        slot.release(held);
        assert_eq!(count, entered.load(Relaxed), "two calls held the instance at once");
        assert!(per_thread.iter().all(|n| *n > 100), "a thread barely entered: {per_thread:?}");
        free(slot);
    }

    #[test]
    fn tokens_are_outside_user_space_never_reused_and_tags_differ() {
        let mut t = STATES.lock();
        let a = t.insert(1, 7, Box::new(1.0f64));
        assert!(is_token(a as usize));
        // SAFETY: every state of tag 7 is an f64.
        unsafe {
            assert_eq!(t.lookup::<f64>(a, 7).copied(), Some(1.0));
            assert!(t.lookup::<f64>(a, 8).is_none());
            assert!(t.remove::<f64>(a, 7).is_some());
            assert!(t.lookup::<f64>(a, 7).is_none());
            let b = t.insert(1, 7, Box::new(2.0f64));
            assert_ne!(a, b);
            assert_eq!(t.remove_all::<f64>(1), 1);
        }
        assert!(!is_token(&STATES as *const _ as usize));
        let boxed = Box::new(0u64);
        assert!(!is_token(&*boxed as *const u64 as usize));
        assert_ne!(tag_of(b"FMI2STAT", "{a}"), tag_of(b"FMI2STAT", "{b}"));
        assert_ne!(tag_of(b"FMI2STAT", "{a}"), tag_of(b"FMI3STAT", "{a}"));
        assert_ne!(tag_of(b"", ""), 0);
    }
}
