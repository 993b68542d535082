//! A run: step the simulation, sample every channel on its own clock, write them to the log,
//! show progress, and finish the log properly however the run ends.

use std::io::{Seek, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use base64::Engine;

use crate::case::Case;
use crate::energy;
use crate::log_writer::{LogError, LogWriter, RunInfo, RunStatus};
use crate::messages::{self, particle_layout, Pose, Time};
use crate::simulation::{Instability, Simulation};

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    Finished,
    /// Stopped by this signal number (SIGINT or SIGTERM).
    Interrupted(i32),
    Failed(Instability),
    /// Writing the log failed (disk full, I/O error): the run was stopped there. `flushed_t`
    /// is the simulation time up to which the file holds every message (its last complete
    /// chunk), `None` if nothing was flushed.
    LogFailed {
        message: String,
        flushed_t: Option<f64>,
    },
}

/// What the caller decides about a run.
pub struct RunOptions<'a> {
    pub out: &'a Path,
    pub force: bool,
    pub info: RunInfo,
    /// Set by a signal handler to the signal number; 0 while running.
    pub stop: &'a AtomicUsize,
    pub progress: Progress,
}

/// How progress is shown.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Progress {
    /// Nothing.
    Quiet,
    /// An indicatif bar (on a terminal).
    Bar,
    /// A plain line every ten seconds (not a terminal).
    Lines,
}

/// The result of a run: how it ended, where its log is, and figures for the user.
#[derive(Debug, Clone)]
pub struct RunReport {
    pub outcome: Outcome,
    pub path: PathBuf,
    pub end_t: f64,
    pub steps: u64,
    pub particles: usize,
    pub wall_seconds: f64,
}

/// One channel's sampling clock: sample k is due at k / rate.
#[derive(Debug, Clone, Copy)]
struct Clock {
    rate: f64,
    next: u64,
}

impl Clock {
    fn new(rate: f64) -> Self {
        Self { rate, next: 0 }
    }
    fn due_time(&self) -> f64 {
        if self.rate > 0.0 {
            self.next as f64 / self.rate
        } else {
            f64::INFINITY
        }
    }
    fn due(&self, t: f64) -> bool {
        t >= self.due_time() - 1e-12
    }
    fn tick(&mut self, t: f64) {
        while self.due(t) {
            self.next += 1;
        }
    }
}

struct Clocks {
    gauges: Clock,
    surface: Clock,
    energy: Clock,
    snapshot: Clock,
}

impl Clocks {
    fn next_time(&self) -> f64 {
        [self.gauges, self.surface, self.energy, self.snapshot]
            .iter()
            .map(Clock::due_time)
            .fold(f64::INFINITY, f64::min)
    }
}

/// Run a validated case to its end, a signal, or an instability, logging to `opts.out`
/// (created here; an error creating it is returned before anything runs).
pub fn run(case: &Case, opts: &RunOptions) -> Result<RunReport, LogError> {
    let log = LogWriter::create(opts.out, opts.force, case, opts.info.clone())?;
    Ok(run_with_log(case, opts, log))
}

/// Run with a log already created. Never fails: a write error mid-run stops the run and is
/// reported as [`Outcome::LogFailed`] (what was flushed before it stays readable).
pub fn run_with_log<W: Write + Seek>(
    case: &Case,
    opts: &RunOptions,
    mut log: LogWriter<W>,
) -> RunReport {
    let started = Instant::now();
    let path = log.path().to_path_buf();
    let mut sim = Simulation::new(case);
    let mut out = Sampler::new(&mut sim);
    let o = case.output;
    let mut clocks = Clocks {
        gauges: Clock::new(o.gauge_rate),
        surface: Clock::new(o.surface_rate),
        energy: Clock::new(o.energy_rate),
        snapshot: Clock::new(o.snapshot_rate),
    };
    let bar = ProgressView::new(opts.progress, case.duration);
    let duration = case.duration;
    let log_failed = |e: LogError, log: &LogWriter<W>| Outcome::LogFailed {
        message: e.to_string(),
        flushed_t: log.flushed_t(),
    };
    let mut outcome = match out.sample_due(&mut sim, &mut clocks, &mut log, true) {
        Ok(()) => None,
        Err(e) => Some(log_failed(e, &log)),
    };
    while outcome.is_none() {
        let signal = opts.stop.load(Ordering::Relaxed);
        if signal != 0 {
            outcome = Some(Outcome::Interrupted(signal as i32));
            break;
        }
        if sim.t >= duration - 1e-12 {
            outcome = Some(Outcome::Finished);
            break;
        }
        // Land exactly on the next sample time (or the end), never overshoot it.
        let target = clocks.next_time().min(duration);
        let mut dt = sim.stable_dt();
        let landing = sim.t + dt >= target - 1e-9 * dt;
        if landing {
            dt = target - sim.t;
        } else if sim.t + 2.0 * dt > target {
            dt = 0.5 * (target - sim.t);
        }
        if let Err(e) = sim.advance(dt) {
            outcome = Some(Outcome::Failed(e));
            break;
        }
        if landing {
            sim.t = target;
        }
        if let Err(e) = out.sample_due(&mut sim, &mut clocks, &mut log, false) {
            outcome = Some(log_failed(e, &log));
            break;
        }
        bar.update(&sim, started.elapsed());
    }
    bar.finish();
    let outcome = outcome.expect("the loop only ends with an outcome");
    if matches!(outcome, Outcome::Interrupted(_)) && opts.progress != Progress::Quiet {
        eprintln!(
            "stopping at t = {:.4} s: finishing the log (further signals are ignored)",
            sim.t
        );
    }
    let outcome = match finish_log(&mut sim, &mut out, log, outcome) {
        Ok(o) => o,
        Err((e, flushed_t)) => Outcome::LogFailed {
            message: e.to_string(),
            flushed_t,
        },
    };
    RunReport {
        outcome,
        path,
        end_t: sim.t,
        steps: sim.step,
        particles: sim.particles.len(),
        wall_seconds: started.elapsed().as_secs_f64(),
    }
}

/// The last samples, the `/events` record of why the run stopped, the final `run` record, and
/// the summary and footer. After a write error nothing more is attempted (the writer refuses
/// anyway): the file keeps its complete chunks.
fn finish_log<W: Write + Seek>(
    sim: &mut Simulation,
    out: &mut Sampler,
    mut log: LogWriter<W>,
    outcome: Outcome,
) -> Result<Outcome, (LogError, Option<f64>)> {
    let status = match &outcome {
        Outcome::Finished => RunStatus::Finished,
        Outcome::Interrupted(_) => RunStatus::Interrupted,
        Outcome::Failed(_) => RunStatus::Failed,
        Outcome::LogFailed { .. } => return Ok(outcome),
    };
    let mut write = || -> Result<(), LogError> {
        match &outcome {
            Outcome::Failed(e) => {
                out.event(&mut log, sim.t, messages::log_level::ERROR, &e.to_string())?;
            }
            Outcome::Interrupted(sig) => {
                let msg = format!(
                    "stopped by signal {sig} ({}) at t = {:.4} s, step {}",
                    signal_name(*sig),
                    sim.t,
                    sim.step
                );
                out.event(&mut log, sim.t, messages::log_level::WARNING, &msg)?;
            }
            _ => {}
        }
        out.final_samples(sim, &mut log)
    };
    if let Err(e) = write() {
        return Err((e, log.flushed_t()));
    }
    let flushed = log.flushed_t();
    log.finish(status, sim.t).map_err(|e| (e, flushed))?;
    Ok(outcome)
}

/// The usual name of the signals a run stops on.
pub fn signal_name(sig: i32) -> &'static str {
    match sig {
        2 => "SIGINT",
        15 => "SIGTERM",
        _ => "signal",
    }
}

/// Turns the simulation state into messages.
struct Sampler {
    potential0: f64,
    /// (x, bed height) of every `/surface` grid point.
    surface_x: Vec<(f64, f64)>,
    surface_dx: f64,
    /// (topic, x, bed height) of every gauge.
    gauges: Vec<(String, f64, f64)>,
    /// Last time each kind of sample was written, so the end does not write it twice.
    last_energy: f64,
    last_gauges: f64,
    last_surface: f64,
    last_snapshot: f64,
}

impl Sampler {
    fn new(sim: &mut Simulation) -> Self {
        let case = &sim.case;
        let dx = case.output.surface_dx.unwrap_or(case.resolution.dp);
        let n = (case.tank.length / dx).floor() as usize;
        let surface_x = (0..n)
            .map(|i| {
                let x = (i as f64 + 0.5) * dx;
                (x, case.bed_height(x))
            })
            .collect();
        let gauges = case
            .gauges
            .iter()
            .map(|g| (messages::gauge_topic(&g.name), g.x, case.bed_height(g.x)))
            .collect();
        let e = energy::measure(
            &sim.particles,
            &sim.eos,
            case.physics.gravity,
            &sim.walls(0.0),
            sim.penalty().as_ref(),
        );
        Sampler {
            potential0: e.potential_abs,
            surface_x,
            surface_dx: dx,
            gauges,
            last_energy: f64::NAN,
            last_gauges: f64::NAN,
            last_surface: f64::NAN,
            last_snapshot: f64::NAN,
        }
    }

    fn sample_due<W: Write + Seek>(
        &mut self,
        sim: &mut Simulation,
        clocks: &mut Clocks,
        log: &mut LogWriter<W>,
        first: bool,
    ) -> Result<(), LogError> {
        let t = sim.t;
        if clocks.gauges.due(t) {
            self.gauges(sim, log)?;
            clocks.gauges.tick(t);
        }
        if clocks.surface.due(t) {
            self.surface(sim, log)?;
            clocks.surface.tick(t);
        }
        if clocks.energy.due(t) {
            self.energy(sim, log)?;
            clocks.energy.tick(t);
        }
        if clocks.snapshot.due(t) || (first && clocks.snapshot.rate == 0.0) {
            self.snapshot(sim, log)?;
            clocks.snapshot.tick(t);
        }
        Ok(())
    }

    /// The last values of every channel at the moment the run stops, unless just written.
    fn final_samples<W: Write + Seek>(
        &mut self,
        sim: &mut Simulation,
        log: &mut LogWriter<W>,
    ) -> Result<(), LogError> {
        let t = sim.t;
        if self.last_gauges != t {
            self.gauges(sim, log)?;
        }
        if self.last_surface != t {
            self.surface(sim, log)?;
        }
        if self.last_energy != t {
            self.energy(sim, log)?;
        }
        if self.last_snapshot != t {
            self.snapshot(sim, log)?;
        }
        Ok(())
    }

    fn gauges<W: Write + Seek>(
        &mut self,
        sim: &mut Simulation,
        log: &mut LogWriter<W>,
    ) -> Result<(), LogError> {
        let t = sim.t;
        let points: Vec<(f64, f64)> = self.gauges.iter().map(|g| (g.1, g.2)).collect();
        let eta = sim.surface_probe().elevations(&points);
        for ((topic, _, _), eta) in self.gauges.iter().zip(eta) {
            log.write(topic, t, &messages::Gauge { t, eta })?;
        }
        self.last_gauges = t;
        Ok(())
    }

    fn surface<W: Write + Seek>(
        &mut self,
        sim: &mut Simulation,
        log: &mut LogWriter<W>,
    ) -> Result<(), LogError> {
        let t = sim.t;
        let eta = sim.surface_probe().elevations(&self.surface_x);
        let msg = messages::Surface {
            t,
            x0: self.surface_x.first().map_or(0.0, |p| p.0),
            dx: self.surface_dx,
            eta,
        };
        log.write(messages::TOPIC_SURFACE, t, &msg)?;
        self.last_surface = t;
        Ok(())
    }

    /// `/energy`, `/flap` and `/solver`, on the energy clock.
    fn energy<W: Write + Seek>(
        &mut self,
        sim: &mut Simulation,
        log: &mut LogWriter<W>,
    ) -> Result<(), LogError> {
        let t = sim.t;
        let flap = sim.flap_state(t);
        let e = energy::measure(
            &sim.particles,
            &sim.eos,
            sim.case.physics.gravity,
            &sim.walls(t),
            sim.penalty().as_ref(),
        );
        let moment = sim.sample_state();
        log.write(
            messages::TOPIC_ENERGY,
            t,
            &e.message(t, self.potential0, sim.flap_work),
        )?;
        log.write(
            messages::TOPIC_FLAP,
            t,
            &messages::Flap {
                t,
                angle: flap.angle,
                displacement: flap.displacement,
                angular_velocity: flap.angular_velocity,
                moment,
                power: -moment * flap.angular_velocity,
            },
        )?;
        log.write(
            messages::TOPIC_SOLVER,
            t,
            &messages::Solver {
                t,
                step: sim.step,
                dt: sim.dt,
                max_speed: sim.max_speed(),
                max_density_ratio: sim.max_density_ratio(),
                particles: sim.particles.len() as u64,
            },
        )?;
        self.last_energy = t;
        Ok(())
    }

    /// `/particles`: every fluid particle in id order, then the wall particles (ids after
    /// the fluid's), packed as [`particle_layout`].
    fn snapshot<W: Write + Seek>(
        &mut self,
        sim: &mut Simulation,
        log: &mut LogWriter<W>,
    ) -> Result<(), LogError> {
        // Walls placed and extrapolated at this very state, whatever else was sampled.
        sim.sample_state();
        let t = sim.t;
        let p = &sim.particles;
        let stride = particle_layout::STRIDE as usize;
        let walls = sim.wall_particles();
        let n_walls = walls.map_or(0, |w| w.len());
        let mut data = vec![0u8; (p.len() + n_walls) * stride];
        let mut put = |id: usize, floats: [f64; 7], kind: u8| {
            let rec = &mut data[id * stride..(id + 1) * stride];
            for (k, v) in floats.iter().enumerate() {
                rec[4 * k..4 * k + 4].copy_from_slice(&(*v as f32).to_le_bytes());
            }
            let io = particle_layout::ID_OFFSET as usize;
            rec[io..io + 4].copy_from_slice(&(id as u32).to_le_bytes());
            rec[particle_layout::KIND_OFFSET as usize] = kind;
        };
        for i in 0..p.len() {
            let floats = [
                p.x[i],
                p.y[i],
                0.0,
                p.vx[i],
                p.vy[i],
                sim.eos.pressure(p.rho[i]),
                p.rho[i],
            ];
            put(p.id[i] as usize, floats, particle_layout::KIND_FLUID);
        }
        if let Some(w) = walls {
            for j in 0..w.len() {
                let floats = [w.x[j], w.y[j], 0.0, w.vx[j], w.vy[j], w.p[j], w.rho[j]];
                put(p.len() + j, floats, w.kind[j]);
            }
        }
        let msg = messages::PointCloud {
            timestamp: Time::from_seconds(t),
            frame_id: "tank".into(),
            pose: Pose::IDENTITY,
            point_stride: particle_layout::STRIDE,
            fields: particle_layout::fields(),
            data: base64::engine::general_purpose::STANDARD.encode(&data),
        };
        log.write(messages::TOPIC_PARTICLES, t, &msg)?;
        self.last_snapshot = t;
        Ok(())
    }

    fn event<W: Write + Seek>(
        &self,
        log: &mut LogWriter<W>,
        t: f64,
        level: u8,
        message: &str,
    ) -> Result<(), LogError> {
        let msg = messages::Log {
            timestamp: Time::from_seconds(t),
            level,
            message: message.to_string(),
            name: "wavetank".into(),
            file: file!().into(),
            line: line!(),
        };
        log.write(messages::TOPIC_EVENTS, t, &msg)?;
        // An event says why the run stops or what went wrong: put it in the file now.
        log.flush()
    }
}

/// Progress on stderr: a bar on a terminal, plain lines otherwise.
struct ProgressView {
    mode: Progress,
    bar: Option<indicatif::ProgressBar>,
    last_line: std::cell::Cell<Instant>,
    duration: f64,
}

impl ProgressView {
    fn new(mode: Progress, duration: f64) -> Self {
        let bar = (mode == Progress::Bar).then(|| {
            let b = indicatif::ProgressBar::new(1000);
            b.set_style(
                indicatif::ProgressStyle::with_template(
                    "{bar:40} t = {msg} [{elapsed_precise} elapsed, ETA {eta}]",
                )
                .expect("a valid template"),
            );
            b
        });
        Self {
            mode,
            bar,
            last_line: std::cell::Cell::new(Instant::now()),
            duration,
        }
    }

    fn update(&self, sim: &Simulation, elapsed: Duration) {
        let frac = (sim.t / self.duration).clamp(0.0, 1.0);
        let rate = sim.step as f64 / elapsed.as_secs_f64().max(1e-9);
        let msg = format!("{:.3} / {:.3} s, {:.0} steps/s", sim.t, self.duration, rate);
        match self.mode {
            Progress::Quiet => {}
            Progress::Bar => {
                if sim.step.is_multiple_of(20) {
                    if let Some(b) = &self.bar {
                        b.set_position((frac * 1000.0) as u64);
                        b.set_message(msg);
                    }
                }
            }
            Progress::Lines => {
                if self.last_line.get().elapsed() >= Duration::from_secs(10) {
                    self.last_line.set(Instant::now());
                    let eta = elapsed.as_secs_f64() * (1.0 - frac) / frac.max(1e-9);
                    eprintln!("t = {msg}, {:.0} % done, ETA {eta:.0} s", frac * 100.0);
                }
            }
        }
    }

    fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::RefCell;
    use std::io;
    use std::rc::Rc;

    /// A disk that fills up: accepts `limit` bytes, then fails every write with ENOSPC.
    struct FullDisk {
        bytes: Rc<RefCell<Vec<u8>>>,
        limit: usize,
    }

    impl Write for FullDisk {
        fn write(&mut self, b: &[u8]) -> io::Result<usize> {
            let mut bytes = self.bytes.borrow_mut();
            let room = self.limit.saturating_sub(bytes.len());
            if room == 0 {
                return Err(io::Error::from_raw_os_error(28));
            }
            let n = room.min(b.len());
            bytes.extend_from_slice(&b[..n]);
            Ok(n)
        }
        fn flush(&mut self) -> io::Result<()> {
            Ok(())
        }
    }

    impl Seek for FullDisk {
        fn seek(&mut self, pos: io::SeekFrom) -> io::Result<u64> {
            let len = self.bytes.borrow().len() as u64;
            match pos {
                io::SeekFrom::Current(0) | io::SeekFrom::End(0) => Ok(len),
                io::SeekFrom::Start(p) if p == len => Ok(len),
                _ => Err(io::Error::other("the log writer never seeks back")),
            }
        }
    }

    fn tiny(sets: &[&str]) -> Case {
        let json = r#"{"name": "t", "tank": {"length": 1.5, "height": 0.2, "water_depth": 0.1},
            "wavemaker": {"kind": "flap", "amplitude": 0.01, "period": 0.8, "ramp": 0.5},
            "resolution": {"dp": 0.01}, "duration": 0.5, "gauges": [{"name": "G", "x": 0.3}],
            "output": {"gauge_rate": 50.0, "surface_rate": 10.0, "snapshot_rate": 2.0,
                       "energy_rate": 50.0, "flush_interval": 0.000001}}"#;
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        Case::from_json_with_sets(json, &sets).unwrap()
    }

    fn info() -> RunInfo {
        RunInfo {
            started_utc: "2000-01-01T00:00:00Z".into(),
            threads: 1,
            command: "test".into(),
        }
    }

    /// Run `case` on a disk of `limit` bytes with the stop flag preset to `signal` (0: none).
    fn run_on_disk(case: &Case, limit: usize, signal: usize) -> (RunReport, Rc<RefCell<Vec<u8>>>) {
        let bytes = Rc::new(RefCell::new(Vec::new()));
        let disk = FullDisk {
            bytes: Rc::clone(&bytes),
            limit,
        };
        let path = Path::new("disk.mcap");
        let log = LogWriter::new(disk, path, case, info()).unwrap();
        let stop = AtomicUsize::new(signal);
        let opts = RunOptions {
            out: path,
            force: false,
            info: info(),
            stop: &stop,
            progress: Progress::Quiet,
        };
        (run_with_log(case, &opts, log), bytes)
    }

    /// The disk fills mid-run: the run stops with the OS error, no panic, and every message up
    /// to the reported flushed time is in the bytes written.
    #[test]
    fn a_full_disk_stops_the_run_and_keeps_what_was_flushed() {
        let case = tiny(&[]);
        let (r, bytes) = run_on_disk(&case, 16_000, 0);
        let Outcome::LogFailed { message, flushed_t } = &r.outcome else {
            panic!("expected a log failure, got {:?}", r.outcome);
        };
        assert!(message.contains("No space left on device"), "{message}");
        let flushed = flushed_t.expect("some data were flushed");
        assert!(
            flushed > 0.0 && flushed <= r.end_t && r.end_t < case.duration,
            "flushed {flushed}, stopped {}",
            r.end_t
        );
        let bytes = bytes.borrow();
        assert_eq!(bytes.len(), 16_000);
        let mut last = None;
        for m in mcap::MessageStream::new(&bytes).unwrap() {
            match m {
                Ok(m) => last = Some(m.log_time),
                Err(_) => break,
            }
        }
        assert_eq!(last, Some(messages::seconds_to_nanos(flushed)));
    }

    /// The same run with room to spare finishes, and a stop flag set before the first step
    /// ends it as interrupted at t = 0 with every channel written once.
    #[test]
    fn a_stop_before_the_first_step_still_finishes_the_log() {
        let case = tiny(&[]);
        let (r, bytes) = run_on_disk(&case, usize::MAX, 15);
        assert_eq!(r.outcome, Outcome::Interrupted(15));
        assert_eq!((r.end_t, r.steps), (0.0, 0));
        let bytes = bytes.borrow();
        let summary = mcap::read::Summary::read(&bytes)
            .unwrap()
            .expect("finished");
        assert!(summary.stats.unwrap().message_count > 0);
    }
}
