//! The mission against power loss, exhaustively: the vent mission runs on simulated NOR flash
//! (16-byte granule, 64-byte sectors, written and read through the driver; and 8-byte granule,
//! 128-byte sectors, read in place) and on FRAM (memory-mapped: the runtime's in-place fast
//! path; and written through the driver), uncut once, then cut at every unit of storage work it
//! did (every byte of every write, every sector of every erase), rebooted from the bytes that
//! survived, found and resumed (or restarted, when nothing had been committed) and run to its
//! end. Every resumed mission must:
//!
//! * (a) have found the latest record whose commit had returned, or the one being committed
//!   when the power went, never a torn one (its frame must load);
//! * (b) lose no step committed before the cut (the found step is at least the last committed);
//! * (c) end exactly as the uncut mission did (the same steps, rewards, belief digests and
//!   summary).
//!
//! Double-cut series cut once, resume, and then cut the resumed mission at every unit of its
//! own work, from the resume's copy of its slot on: for every commit after the first, a first
//! cut in the erase, the frame and the record of its save. Run with `--nocapture` to see the
//! counts: the test asserts that the cut points tried are as many as the units the uncut run
//! counted, and that each cut happened where it was set.
//!
//! The slots alone, with frames of known bytes: the old protocol's in-place resume (refused by
//! NOR, torn by a cut on FRAM), [`clear`] cut at every unit, and a new episode started over
//! the last one's record and cut at every unit.

extern crate std;

use crate::platform::{Executed, NoWatchdog, Platform, PlatformError};
use crate::record::{decode, encode, Record, RECORD_BYTES};
use crate::recovery::{clear, find, Found, Recovery};
use crate::runtime::{
    resume_episode, run_episode, EpisodeSummary, Event, Mission, MissionError, NoTicks,
    ResumeError, Vehicle,
};
use crate::sim_storage::{Cells, SimStorage};
use crate::storage::{record_area, round_up, slot_bytes_for, Slot, SlotStorage, StorageError};
use core::cell::Cell;
use shm_core::agent::ShmAgent;
use shm_core::planner::{Budget, SearchConfig, ShmBranching};
use shm_core::problem::{Action, Problem};
use shm_core::rng::{rng_from_seed, Rng};
use shm_scenarios::vent::{Vent, VentState};
use std::boxed::Box;
use std::println;
use std::string::String;
use std::vec::Vec;

/// The committed figures: every line a series prints must be one of the file's, so a change
/// that moves a count fails here until the file is regenerated (the command is its first line)
/// and the figures quoted from it (`docs/firmware.md`, the README) are checked again.
const COMMITTED: &str = include_str!("../../results/power-loss/cuts.txt");

/// Prints a figure line and holds it to [`COMMITTED`].
fn report(line: String) {
    println!("{line}");
    assert!(
        COMMITTED.lines().any(|l| l == line),
        "not in results/power-loss/cuts.txt (regenerate it with the command on its first line): {line}"
    );
}

/// A small agent: 16 particles, so that a frame is about 200 bytes and a cut run is quick.
type A = ShmAgent<Vent, 16, 128, 64>;

const PARTICLES: usize = 16;

/// Six steps (four sniffs, two moves: observations, belief updates and rewards), so seven
/// checkpoints alternate between the two slots.
const MISSION: Mission = Mission {
    search: SearchConfig::DEFAULT,
    budget: Budget::new(60, 10),
    particles: PARTICLES,
    max_steps: 6,
};

/// Room for a frame (rounded up to any granule).
const FRAME_ROOM: usize = round_up(
    shm_core::checkpoint::max_len(VentState::MAX_ENCODED_LEN, PARTICLES),
    64,
);

fn prior(p: &Vent, r: &mut Rng) -> VentState {
    p.sample_initial(r)
}

fn no_rebuild(_: &mut Vent) -> Result<(), &'static str> {
    Ok(())
}

/// The vent scenario played by its own model; it stops (`Unavailable`) once the storage has
/// lost power, as nothing runs after a power cut.
struct World<'c> {
    state: VentState,
    rng: Rng,
    power: &'c Cell<bool>,
}

impl<'c> World<'c> {
    fn new(power: &'c Cell<bool>) -> Self {
        let mut rng = rng_from_seed(11);
        let state = Vent.sample_initial(&mut rng);
        Self { state, rng, power }
    }
}

impl Platform<Vent> for World<'_> {
    fn execute(
        &mut self,
        p: &Vent,
        action: Action,
    ) -> Result<Executed<<Vent as Problem>::Obs>, PlatformError> {
        if !self.power.get() {
            return Err(PlatformError::Unavailable);
        }
        let step = p.step(&self.state, action, &mut self.rng);
        let observation = if p.is_sensing(action) {
            p.sample_observation(&step.state, action, &mut self.rng)
        } else {
            p.null_observation()
        };
        self.state = step.state;
        Ok(Executed {
            action,
            reward: step.reward,
            observation,
            go_on: !p.is_terminal(&self.state),
            blocked: false,
            illegal: false,
        })
    }

    fn safe_action(&self, p: &Vent) -> Action {
        p.safe_action(&self.state)
    }

    fn world(&self) -> Option<(&VentState, &Rng)> {
        Some((&self.state, &self.rng))
    }

    fn restore_world(&mut self, world: Option<(VentState, Rng)>) -> Result<(), PlatformError> {
        let (state, rng) = world.ok_or(PlatformError::BadWorld)?;
        self.state = state;
        self.rng = rng;
        Ok(())
    }
}

/// A record write seen by the probe: the units it spans and what it commits.
#[derive(Clone, Copy, Debug)]
struct Commit {
    start: u64,
    end: u64,
    slot: Slot,
    seq: u32,
    t: u16,
}

/// The simulated device as the runtime sees it, logging every record write (a write at offset
/// 0) with the units it spans, and telling the platform when the power is gone.
struct Probe<'s, 'a, const G: usize> {
    sim: &'s mut SimStorage<'a, G>,
    power: &'s Cell<bool>,
    commits: Vec<Commit>,
}

impl<const G: usize> Probe<'_, '_, G> {
    fn seen<T>(&self, r: T) -> T {
        self.power.set(self.sim.powered());
        r
    }
}

impl<const G: usize> SlotStorage for Probe<'_, '_, G> {
    const WRITE_GRANULE: usize = G;

    fn slot_len(&self) -> usize {
        self.sim.slot_len()
    }

    fn read(&mut self, slot: Slot, offset: usize, out: &mut [u8]) -> Result<(), StorageError> {
        let r = self.sim.read(slot, offset, out);
        self.seen(r)
    }

    fn write(&mut self, slot: Slot, offset: usize, data: &[u8]) -> Result<(), StorageError> {
        // The stores made in place before belong to the frame, not to this write.
        let _ = self.sim.settle();
        let start = self.sim.units();
        if offset == 0 {
            if let Some((r, seq, _)) = decode(data, usize::MAX) {
                self.commits.push(Commit {
                    start,
                    end: start + data.len() as u64,
                    slot,
                    seq,
                    t: r.t,
                });
            }
        }
        let r = self.sim.write(slot, offset, data);
        self.seen(r)
    }

    fn erase(&mut self, slot: Slot) -> Result<(), StorageError> {
        let r = self.sim.erase(slot);
        self.seen(r)
    }

    fn view(&self, slot: Slot) -> Option<&[u8]> {
        self.sim.view(slot)
    }

    fn view_mut(&mut self, slot: Slot) -> Option<&mut [u8]> {
        let _ = self.sim.settle();
        self.power.set(self.sim.powered());
        self.sim.view_mut(slot)
    }
}

/// What the tests compare of a step.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Step {
    t: u16,
    action: Action,
    reward_bits: u32,
    digest: u32,
}

/// A run's reported steps, its record writes and the device's units.
struct Run<R> {
    steps: Vec<Step>,
    commits: Vec<Commit>,
    units: u64,
    result: R,
}

fn step_of(ev: &Event) -> Option<Step> {
    match ev {
        Event::Step(s) => Some(Step {
            t: s.t,
            action: s.action,
            reward_bits: s.reward.to_bits(),
            digest: s.digest,
        }),
        Event::Start { .. } => None,
    }
}

/// Episode 0 from its start on `sim`.
fn fresh<const G: usize>(
    sim: &mut SimStorage<'_, G>,
    scratch: &mut [u8],
) -> Run<Result<EpisodeSummary, MissionError>> {
    let power = Cell::new(true);
    let mut agent = Box::new(A::new(ShmBranching));
    let mut world = World::new(&power);
    let mut probe = Probe {
        sim,
        power: &power,
        commits: Vec::new(),
    };
    let mut steps = Vec::new();
    let vehicle = Vehicle {
        platform: &mut world,
        storage: Some(&mut probe),
        scratch,
        watchdog: &mut NoWatchdog,
    };
    let result = run_episode(
        &mut Vent,
        &mut *agent,
        &MISSION,
        0,
        5,
        prior,
        vehicle,
        no_rebuild,
        &mut NoTicks,
        |ev| steps.extend(step_of(ev)),
    );
    Run {
        steps,
        units: probe.sim.units(),
        commits: probe.commits,
        result,
    }
}

/// The mission resumed from `found` on `sim`, with a new agent and a new platform.
fn resumed<const G: usize>(
    sim: &mut SimStorage<'_, G>,
    scratch: &mut [u8],
    found: &Found,
) -> Run<Result<(u32, EpisodeSummary), ResumeError>> {
    let power = Cell::new(true);
    let mut agent = Box::new(A::new(ShmBranching));
    let mut world = World::new(&power);
    let mut probe = Probe {
        sim,
        power: &power,
        commits: Vec::new(),
    };
    let mut steps = Vec::new();
    let result = resume_episode(
        &mut Vent,
        &mut *agent,
        &MISSION,
        &mut world,
        &mut probe,
        scratch,
        &mut NoWatchdog,
        found,
        no_rebuild,
        &mut NoTicks,
        |ev| steps.extend(step_of(ev)),
    );
    Run {
        steps,
        units: probe.sim.units(),
        commits: probe.commits,
        result,
    }
}

/// A device kind under test.
#[derive(Clone, Copy, Debug)]
struct Kind {
    name: &'static str,
    cells: Cells,
    /// Mapped: written and read in place (FRAM), read in place (NOR).
    mapped: bool,
}

const NOR: Kind = Kind {
    name: "NOR flash, 16-byte granule, 64-byte sectors, driver",
    cells: Cells::Nor { sector: 64 },
    mapped: false,
};
const NOR_XIP: Kind = Kind {
    name: "NOR flash, 8-byte granule, 128-byte sectors, read in place",
    cells: Cells::Nor { sector: 128 },
    mapped: true,
};
const FRAM_MAPPED: Kind = Kind {
    name: "FRAM, memory-mapped (in-place saves)",
    cells: Cells::Fram,
    mapped: true,
};
const FRAM_DRIVER: Kind = Kind {
    name: "FRAM, driver",
    cells: Cells::Fram,
    mapped: false,
};

/// The buffers of one device: both slots, the mapped FRAM's copy of a slot, the scratch.
struct Bench<const G: usize> {
    kind: Kind,
    mem: Vec<u8>,
    before: Vec<u8>,
    scratch: Vec<u8>,
}

impl<const G: usize> Bench<G> {
    fn new(kind: Kind) -> Self {
        let mut slot = slot_bytes_for(FRAME_ROOM, G);
        if let Cells::Nor { sector } = kind.cells {
            slot = slot.div_ceil(sector) * sector;
        }
        let mut b = Self {
            kind,
            mem: std::vec![0; 2 * slot],
            before: std::vec![0; slot],
            scratch: std::vec![0; if kind.mapped && kind.cells == Cells::Fram { 0 } else { FRAME_ROOM }],
        };
        b.blank();
        b
    }

    /// A new part: erased NOR, zeroed FRAM.
    fn blank(&mut self) {
        let erased = match self.kind.cells {
            Cells::Nor { .. } => 0xFF,
            Cells::Fram => 0,
        };
        self.mem.fill(erased);
    }

    /// The device over the buffers as they are, and the scratch.
    fn device(&mut self) -> (SimStorage<'_, G>, &mut [u8]) {
        let sim = match (self.kind.cells, self.kind.mapped) {
            (Cells::Nor { sector }, false) => SimStorage::nor(&mut self.mem, sector),
            (Cells::Nor { sector }, true) => {
                SimStorage::nor(&mut self.mem, sector).map(SimStorage::with_mapped_reads)
            }
            (Cells::Fram, true) => SimStorage::fram_mapped(&mut self.mem, &mut self.before),
            (Cells::Fram, false) => SimStorage::fram(&mut self.mem),
        };
        (sim.unwrap(), &mut self.scratch)
    }
}

/// The uncut mission: its steps and summary.
struct Reference {
    steps: Vec<Step>,
    sum: EpisodeSummary,
}

/// After a cut at unit `n` of a run whose record writes were `commits` (with `baseline`, the
/// latest record in storage when that run began): reboots, checks what is found against (a)
/// and (b), resumes or restarts it to the end and checks (c). Returns what was found.
fn check_after_cut<const G: usize>(
    sim: SimStorage<'_, G>,
    scratch: &mut [u8],
    baseline: Option<(u32, u16)>,
    commits: &[Commit],
    n: u64,
    reference: &Reference,
    what: &str,
) -> Option<Found> {
    assert_eq!(sim.lost_at(), Some(n), "{what}: the cut did not happen");
    assert_eq!(
        sim.refused(),
        0,
        "{what}: a program over a programmed granule"
    );
    let mut sim = sim.reboot();
    let found = find(&mut sim);
    let done = commits
        .iter()
        .rfind(|c| c.end <= n)
        .map(|c| (c.seq, c.t))
        .or(baseline);
    let torn = commits
        .iter()
        .find(|c| c.start <= n && n < c.end)
        .map(|c| (c.seq, c.t));
    let Some(f) = found else {
        assert_eq!(done, None, "{what}: a committed record was lost");
        let run = fresh(&mut sim, scratch);
        assert_eq!(run.result, Ok(reference.sum), "{what}: restarted");
        assert_eq!(run.steps, reference.steps, "{what}: restarted");
        assert_eq!(sim.refused(), 0, "{what}: restarted");
        return None;
    };
    let got = Some((f.seq, f.record.t));
    assert!(
        got == done || got == torn,
        "{what}: (a) found seq {} t {}, last committed {done:?}, being committed {torn:?}",
        f.seq,
        f.record.t
    );
    if let Some((_, t)) = done {
        assert!(f.record.t >= t, "{what}: (b) committed step {t} lost");
    }
    let run = resumed(&mut sim, scratch, &f);
    assert_eq!(
        run.result,
        Ok((0, reference.sum)),
        "{what}: (a)/(c) resumed from seq {} t {}",
        f.seq,
        f.record.t
    );
    assert_eq!(
        run.steps[..],
        reference.steps[usize::from(f.record.t)..],
        "{what}: (c)"
    );
    assert_eq!(sim.refused(), 0, "{what}: resumed");
    Some(f)
}

/// Counts of one series.
#[derive(Clone, Copy, Debug, Default)]
struct Counts {
    cuts: u64,
    bytes: u64,
    sectors: u64,
    resumed: u64,
    restarted: u64,
}

/// The uncut mission on a blank device: its steps and summary, its record writes, and the
/// device's counts.
fn reference<const G: usize>(bench: &mut Bench<G>) -> (Reference, Vec<Commit>, Counts) {
    bench.blank();
    let (mut sim, scratch) = bench.device();
    let run = fresh(&mut sim, scratch);
    let sum = run.result.unwrap();
    assert_eq!(sim.refused(), 0);
    for slot in 0..2 {
        let n = run.commits.iter().filter(|c| c.slot == slot).count();
        assert!(n >= 2, "slot {slot} committed {n} times");
    }
    let counts = Counts {
        bytes: sim.bytes_programmed(),
        sectors: sim.sectors_erased(),
        ..Counts::default()
    };
    assert_eq!(run.units, counts.bytes + counts.sectors);
    let reference = Reference {
        steps: run.steps,
        sum,
    };
    (reference, run.commits, counts)
}

/// Cuts the mission from its start at every unit.
fn single_series<const G: usize>(kind: Kind) -> Counts {
    let mut bench = Bench::<G>::new(kind);
    let (reference, commits, mut counts) = reference(&mut bench);
    for n in 0..counts.bytes + counts.sectors {
        bench.blank();
        let (sim, scratch) = bench.device();
        let mut sim = sim.with_power_cut(n).with_seed(n);
        let _ = fresh(&mut sim, scratch);
        let what = std::format!("{}: cut at {n}", kind.name);
        match check_after_cut(sim, scratch, None, &commits, n, &reference, &what) {
            Some(_) => counts.resumed += 1,
            None => counts.restarted += 1,
        }
        counts.cuts += 1;
    }
    assert_eq!(counts.cuts, counts.bytes + counts.sectors);
    report(std::format!(
        "{}: single cut: {} cut points tried = {} bytes programmed + {} sectors erased \
         ({} resumed, {} restarted)",
        kind.name,
        counts.cuts,
        counts.bytes,
        counts.sectors,
        counts.resumed,
        counts.restarted
    ));
    counts
}

/// Cuts the mission at `first`, reboots, and cuts the resumed mission at every unit of its
/// work (the resume's copy first).
fn double_series<const G: usize>(kind: Kind, first: u64, label: &str) -> Counts {
    let mut bench = Bench::<G>::new(kind);
    let (reference, _, _) = reference(&mut bench);
    bench.blank();
    let found = {
        let (sim, scratch) = bench.device();
        let mut sim = sim.with_power_cut(first).with_seed(first);
        let _ = fresh(&mut sim, scratch);
        assert_eq!(sim.lost_at(), Some(first));
        let mut sim = sim.reboot();
        find(&mut sim).expect("a committed record before the first cut")
    };
    let snapshot = bench.mem.clone();
    let baseline = Some((found.seq, found.record.t));
    // The resumed mission uncut: the units of its work.
    let (mut sim, scratch) = bench.device();
    let second = resumed(&mut sim, scratch, &found);
    assert_eq!(second.result, Ok((0, reference.sum)));
    assert_eq!(sim.refused(), 0);
    let mut counts = Counts {
        bytes: sim.bytes_programmed(),
        sectors: sim.sectors_erased(),
        ..Counts::default()
    };
    assert_eq!(second.units, counts.bytes + counts.sectors);
    for m in 0..second.units {
        bench.mem.copy_from_slice(&snapshot);
        let (sim, scratch) = bench.device();
        let mut sim = sim.with_power_cut(m).with_seed(m ^ (first << 32));
        let _ = resumed(&mut sim, scratch, &found);
        let what = std::format!("{}: cut at {first} ({label}), then at {m}", kind.name);
        match check_after_cut(
            sim,
            scratch,
            baseline,
            &second.commits,
            m,
            &reference,
            &what,
        ) {
            Some(_) => counts.resumed += 1,
            None => counts.restarted += 1,
        }
        counts.cuts += 1;
    }
    assert_eq!(counts.cuts, counts.bytes + counts.sectors);
    report(std::format!(
        "{}: double cut, first at unit {first} ({label}, resumed from t {} seq {}): {} cut \
         points tried = {} bytes programmed + {} sectors erased ({} resumed, {} restarted)",
        kind.name,
        found.record.t,
        found.seq,
        counts.cuts,
        counts.bytes,
        counts.sectors,
        counts.resumed,
        counts.restarted
    ));
    counts
}

/// The first cuts of the double series, from the uncut run's record writes: for every commit
/// after the first, at the second unit of its save's erase, in the middle of its frame and in
/// its record (the commit before it is then the latest).
fn first_cuts<const G: usize>(kind: Kind) -> Vec<(u64, &'static str)> {
    let mut bench = Bench::<G>::new(kind);
    let (_, c, _) = reference(&mut bench);
    assert!(c.len() >= 4);
    let mut cuts = Vec::new();
    for k in 1..c.len() {
        cuts.push((c[k - 1].end + 1, "in an erase"));
        cuts.push(((c[k - 1].end + c[k].start) / 2, "mid frame"));
        cuts.push((c[k].start + 5, "in a record"));
    }
    cuts
}

fn all_series<const G: usize>(kind: Kind) {
    let single = single_series::<G>(kind);
    let (mut total, mut series) = (single.cuts, 0);
    for (first, label) in first_cuts::<G>(kind) {
        total += double_series::<G>(kind, first, label).cuts;
        series += 1;
    }
    report(std::format!(
        "{}: {total} cut points in all ({} single, {series} double-cut series)",
        kind.name,
        single.cuts
    ));
}

#[test]
fn every_power_cut_on_nor_flash_loses_no_committed_step() {
    all_series::<16>(NOR);
}

#[test]
fn every_power_cut_on_nor_flash_read_in_place_loses_no_committed_step() {
    all_series::<8>(NOR_XIP);
}

#[test]
fn every_power_cut_on_mapped_fram_loses_no_committed_step() {
    all_series::<1>(FRAM_MAPPED);
}

#[test]
fn every_power_cut_on_driver_fram_loses_no_committed_step() {
    all_series::<1>(FRAM_DRIVER);
}

// The recovery slots alone, with frames of known bytes: the old in-place resume, a cut clear,
// and a new episode started over the last one's record.

fn nothing(_: &mut ()) -> Result<(), &'static str> {
    Ok(())
}

/// A frame of 40 bytes that says whose it is.
fn frame_byte(episode: u32, t: u16) -> u8 {
    (episode as u8) << 5 | t as u8
}

/// Saves and commits a frame for step `t`.
fn save_frame<S: SlotStorage>(rec: &mut Recovery<'_, (), S>, t: u16) -> Result<(), StorageError> {
    let b = frame_byte(rec.episode(), t);
    let r = rec.save_with(t, 1.0, &EpisodeSummary::default(), |buf: &mut [u8]| {
        buf[..40].fill(b);
        Ok(40)
    });
    r.map_err(|_| StorageError::Device)?;
    rec.commit()
}

/// `found`'s frame reads back as the one saved with its record.
fn frame_matches<S: SlotStorage>(store: &mut S, f: &Found) -> bool {
    let mut frame = [0u8; 40];
    f.len == 40
        && store
            .read(f.slot, record_area(S::WRITE_GRANULE), &mut frame)
            .is_ok()
        && frame == [frame_byte(f.record.episode, f.record.t); 40]
}

/// The resume of the old protocol: the found slot's record rewritten in place with one more
/// resume.
fn old_in_place_resume<S: SlotStorage>(store: &mut S, f: &Found) -> Result<(), StorageError> {
    let record = Record {
        resumes: f.record.resumes + 1,
        ..f.record
    };
    let mut padded = [0u8; round_up(RECORD_BYTES, 64)];
    padded[..RECORD_BYTES].copy_from_slice(&encode(&record, f.seq, f.len));
    store.write(f.slot, 0, &padded[..record_area(S::WRITE_GRANULE)])
}

#[test]
fn the_old_in_place_resume_is_refused_by_nor_and_torn_by_a_cut_on_fram() {
    // NOR: the mission's last record cannot be programmed again without an erase.
    let mut bench = Bench::<16>::new(NOR);
    let _ = reference(&mut bench);
    let (mut sim, _) = bench.device();
    let f = find(&mut sim).unwrap();
    assert_eq!(old_in_place_resume(&mut sim, &f), Err(StorageError::Device));
    assert_eq!(sim.refused(), 1);
    // FRAM: a cut while the record is rewritten leaves the older slot as the later valid one,
    // and the step committed last is lost.
    let mut bench = Bench::<1>::new(FRAM_MAPPED);
    let _ = reference(&mut bench);
    let snapshot = bench.mem.clone();
    let f = {
        let (mut sim, _) = bench.device();
        find(&mut sim).unwrap()
    };
    let mut lost = 0;
    for n in 0..RECORD_BYTES as u64 {
        bench.mem.copy_from_slice(&snapshot);
        let (sim, _) = bench.device();
        let mut sim = sim.with_power_cut(n).with_seed(n);
        assert_eq!(old_in_place_resume(&mut sim, &f), Err(StorageError::Device));
        let mut sim = sim.reboot();
        let g = find(&mut sim).unwrap();
        if g.seq != f.seq {
            assert!(g.record.t < f.record.t);
            lost += 1;
        }
    }
    report(std::format!(
        "old in-place resume on FRAM: {lost} of {RECORD_BYTES} cuts lose committed step {}",
        f.record.t
    ));
    assert!(lost > 0);
}

/// Committed frames of steps 1..=`last` of episode `episode` on `bench`'s device, from slot 0
/// on: the latest is in slot 1 if `last` is even, in slot 0 if it is odd.
fn records<const G: usize>(bench: &mut Bench<G>, episode: u32, last: u16) {
    let (mut sim, scratch) = bench.device();
    let mut rec = Recovery::new(&mut sim, scratch, episode, nothing);
    for t in 1..=last {
        save_frame(&mut rec, t).unwrap();
    }
}

fn clear_series<const G: usize>(kind: Kind, last: u16) -> u64 {
    let mut bench = Bench::<G>::new(kind);
    records(&mut bench, 0, last);
    let snapshot = bench.mem.clone();
    let units = {
        let (mut sim, _) = bench.device();
        clear(&mut sim).unwrap();
        assert_eq!(find(&mut sim), None);
        sim.units()
    };
    for n in 0..units {
        bench.mem.copy_from_slice(&snapshot);
        let (sim, _) = bench.device();
        let mut sim = sim.with_power_cut(n).with_seed(n);
        assert_eq!(clear(&mut sim), Err(StorageError::Device));
        let mut sim = sim.reboot();
        // The latest record, whole, or none: never the older one, whose step is not the last.
        if let Some(f) = find(&mut sim) {
            let latest = (last, u32::from(last));
            assert_eq!((f.record.t, f.seq), latest, "{}: cut at {n}", kind.name);
            assert!(frame_matches(&mut sim, &f), "{}: cut at {n}", kind.name);
        }
    }
    units
}

#[test]
fn a_clear_cut_short_leaves_the_latest_record_or_none() {
    let mut n = 0;
    for last in [2, 3] {
        n += clear_series::<16>(NOR, last) + clear_series::<1>(FRAM_MAPPED, last);
    }
    report(std::format!("clear: {n} cut points tried"));
}

fn new_episode_series<const G: usize>(kind: Kind) -> u64 {
    let mut bench = Bench::<G>::new(kind);
    records(&mut bench, 0, 2);
    let snapshot = bench.mem.clone();
    let power = Cell::new(true);
    let episode = |sim: &mut SimStorage<'_, G>, scratch: &mut [u8]| {
        let mut probe = Probe {
            sim,
            power: &power,
            commits: Vec::new(),
        };
        {
            let mut rec = Recovery::new(&mut probe, scratch, 1, nothing);
            for t in 0..3 {
                let _ = save_frame(&mut rec, t);
            }
        }
        probe.commits
    };
    let (units, commits) = {
        let (mut sim, scratch) = bench.device();
        let commits = episode(&mut sim, scratch);
        (sim.units(), commits)
    };
    assert_eq!(commits.len(), 3);
    for n in 0..units {
        bench.mem.copy_from_slice(&snapshot);
        let (sim, scratch) = bench.device();
        let mut sim = sim.with_power_cut(n).with_seed(n);
        let _ = episode(&mut sim, scratch);
        let mut sim = sim.reboot();
        let f = find(&mut sim).unwrap();
        let done = commits.iter().rfind(|c| c.end <= n);
        let torn = commits.iter().find(|c| c.start <= n && n < c.end);
        let ok = match (done, f.record.episode) {
            // The last episode's latest record until the new one's first commit.
            (None, 0) => f.seq == 2,
            (_, 1) => done.is_some_and(|c| c.seq == f.seq) || torn.is_some_and(|c| c.seq == f.seq),
            _ => false,
        };
        assert!(ok, "{}: cut at {n}: found {f:?}", kind.name);
        assert!(frame_matches(&mut sim, &f), "{}: cut at {n}", kind.name);
    }
    units
}

#[test]
fn a_new_episode_over_the_last_ones_record_never_tears_it() {
    let n = new_episode_series::<16>(NOR) + new_episode_series::<1>(FRAM_DRIVER);
    report(std::format!(
        "new episode over an old record: {n} cut points tried"
    ));
}
