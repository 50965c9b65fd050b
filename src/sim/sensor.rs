//! Simulated sensors, advanced on the simulation's fine tick: the wrist
//! force-torque sensor (first-order bandwidth, dead time, sample-and-hold at
//! its own period, Gaussian noise, saturation at its range; paper eq. 6 and
//! section 10; the weight of the tool load, a bias and a linear drift) and
//! the distance sensor.
//!
//! The force-torque sensor sits at the flange with the tool frame's axes and
//! reports the wrench the robot exerts, referred to the tool tip, in base.
//! Its bias and drift are those of its strain gauges: a wrench at the
//! sensor's origin, in its own axes, turning with the wrist. Saturation
//! clips each gauge channel (force and torque at the origin, sensor axes).
//! The weight, the bias and the drift pass the filter and the dead time in
//! the sensor's axes and are turned into base with the wrist as it is when
//! they come out, so a turning wrist shows the sensor's lag against a
//! compensation computed for the orientation now. The contact wrench passes
//! them in base (the wrist turns little while the tool is in contact).
//!
//! Buffers are sized in `new`; `tick` allocates nothing. Noise comes from a
//! seeded ChaCha generator, so a run is the same on every machine.

use nalgebra::{Matrix3, Vector3};
use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::control::Six;
use crate::sim::fault::{FaultKind, Injection};

/// Parameters of the force-torque sensor, in ticks of the simulation.
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct ForceSensorConfig {
    /// Sample period in ticks.
    pub period_ticks: u32,
    /// Dead time in ticks.
    pub delay_ticks: u32,
    /// Tick length (s).
    pub tick: f64,
    /// First-order bandwidth a_s (1/s); `None` for no lag.
    pub bandwidth: Option<f64>,
    /// Standard deviation of the noise on each force component (N) while
    /// the tool is in contact: the process noise of grinding or machining
    /// (paper, section 10 and Fig. 18). Out of contact the sensor is quiet.
    /// Torques get the same figure in Nm scaled by `torque_noise_ratio`.
    pub noise: f64,
    /// Noise on torques relative to forces (Nm per N).
    pub torque_noise_ratio: f64,
    /// Saturation of each force component (N).
    pub range: f64,
    /// Saturation of each torque component (Nm).
    pub torque_range: f64,
    /// Constant offset of the gauges `[force; torque]` (N, Nm), at the
    /// sensor's origin in its own axes.
    pub bias: Six,
    /// Linear drift of the gauges from the start (N/s, Nm/s), same frame.
    pub drift: Six,
    /// The tool tip in the sensor's frame (m): the point readings refer to.
    pub tip: [f64; 3],
    /// Seed of the noise generator.
    pub seed: u64,
}

impl ForceSensorConfig {
    /// True if the sensor reads offsets of its own (bias or drift).
    fn has_offset(&self) -> bool {
        self.bias.iter().chain(&self.drift).any(|v| *v != 0.0)
    }
}

/// When a sensor samples, and which of its filtered values its dead time
/// delivers to a sample: samples every `period` ticks from tick 0, each
/// reading the value filtered `delay` ticks before it. Only those values
/// are kept, one slot per sample in flight, where a delay line of a value
/// per tick would store `period` times as many and read all but one in
/// vain. Counted rather than divided out of the tick count.
///
/// The value for sample n (tick n * period) is stored at tick n * period -
/// delay into slot n mod `slots`; the samples before the first such tick
/// read what the slots were filled with. With `slots` = delay / period + 1
/// no sample's slot is written again before it is read: the next write to
/// it is for sample n + `slots`, at a tick past n * period.
///
/// The ticks between those on which something is due are only counted
/// down: a tick costs a compare and a decrement until the next store or
/// sample.
#[derive(Clone, Copy, Debug)]
struct Schedule {
    period: u32,
    /// The phase (ticks since the last sample, `ticks % period`) of the
    /// next tick on which a value is stored or a sample taken, and the
    /// ticks before it on which nothing is.
    due_phase: u32,
    quiet: u32,
    /// The phase of the ticks whose value a sample reads `delay` ticks on.
    store_phase: u32,
    slots: usize,
    /// The slot the next stored value goes to, and the one the next
    /// sample reads.
    write: usize,
    read: usize,
}

/// What a tick does with a sensor's delay line: store its filtered value
/// in a slot, then read a slot for a sample (the same one when there is
/// no dead time).
#[derive(Clone, Copy, Debug)]
struct Due {
    store: Option<usize>,
    sample: Option<usize>,
}

impl Schedule {
    fn new(period_ticks: u32, delay_ticks: u32) -> Schedule {
        let period = period_ticks.max(1);
        let slots = (delay_ticks / period) as usize + 1;
        Schedule {
            period,
            // tick 0 samples
            due_phase: 0,
            quiet: 0,
            store_phase: (period - delay_ticks % period) % period,
            slots,
            // the first value stored is that of the first sample at or
            // after the dead time, sample ceil(delay / period)
            write: delay_ticks.div_ceil(period) as usize % slots,
            read: 0,
        }
    }

    /// What this tick does; moves on a tick.
    #[inline(always)]
    fn advance(&mut self) -> Due {
        if self.quiet > 0 {
            self.quiet -= 1;
            return Due {
                store: None,
                sample: None,
            };
        }
        let phase = self.due_phase;
        let store = (phase == self.store_phase).then(|| {
            let slot = self.write;
            self.write = next(slot, self.slots);
            slot
        });
        let sample = (phase == 0).then(|| {
            let slot = self.read;
            self.read = next(slot, self.slots);
            slot
        });
        self.plan(next(phase as usize, self.period as usize) as u32);
        Due { store, sample }
    }

    /// Finds the next tick on which something is due from the next tick's
    /// phase `from`: the nearer of the next sample (phase 0) and the next
    /// store. (Compares and differences, not `%`: a division costs more
    /// than a tick; and none of them can overflow.)
    #[inline(always)]
    fn plan(&mut self, from: u32) {
        let period = self.period;
        // ticks from `from` on to phase `to`
        let ahead = |to: u32| {
            if to >= from {
                to - from
            } else {
                period - (from - to)
            }
        };
        self.quiet = ahead(0).min(ahead(self.store_phase));
        self.due_phase = if self.quiet < period - from {
            from + self.quiet
        } else {
            self.quiet - (period - from)
        };
    }
}

/// `i + 1` wrapped to 0 at `n`./// `i + 1` wrapped to 0 at `n`.
#[inline]
fn next(i: usize, n: usize) -> usize {
    if i + 1 == n {
        0
    } else {
        i + 1
    }
}

/// A sensor's signal path: a first-order filter ticked on every tick, the
/// values of it that samples read (see [`Schedule`]) and the held sample.
#[derive(Clone, Debug)]
struct Channel<const N: usize> {
    /// The filter's pole, and `1 - pole`, its input's gain.
    pole: f64,
    gain: f64,
    lag: [f64; N],
    slots: Vec<[f64; N]>,
    held: [f64; N],
}

impl<const N: usize> Channel<N> {
    /// A channel at rest at `value`, the slots of `schedule`.
    fn new(bandwidth: Option<f64>, tick: f64, schedule: &Schedule, value: [f64; N]) -> Self {
        let pole = bandwidth.map_or(0.0, |a| (-a * tick).exp());
        Channel {
            pole,
            gain: 1.0 - pole,
            lag: [0.0; N],
            slots: vec![value; schedule.slots],
            held: value,
        }
    }

    /// Advances the filter one tick with the true signal `u`.
    #[inline]
    fn filter(&mut self, u: &[f64; N]) {
        for (l, x) in self.lag.iter_mut().zip(u) {
            *l = self.pole * *l + self.gain * x;
        }
    }

    /// Keeps the filtered value for a sample in `slot`.
    #[inline]
    fn store(&mut self, slot: usize) {
        if let Some(s) = self.slots.get_mut(slot) {
            *s = self.lag;
        }
    }

    /// The delayed, filtered value kept in `slot`.
    fn delayed(&self, slot: usize) -> [f64; N] {
        self.slots.get(slot).copied().unwrap_or(self.lag)
    }
}

/// The wrist force-torque sensor.
#[derive(Clone, Debug)]
pub struct ForceSensor {
    config: ForceSensorConfig,
    /// The contact wrench: noise is drawn while it is non-zero.
    channel: Channel<6>,
    /// The load's weight, bias and drift in the sensor's axes at the tool
    /// tip; ticked once any is non-zero (it reads zero until then, so
    /// starting it late changes nothing).
    offset: Channel<6>,
    offset_active: bool,
    ticks: u64,
    schedule: Schedule,
    rng: ChaCha8Rng,
    fresh: bool,
    /// Whether the held sample was clipped at the range.
    saturated: bool,
    /// Injected faults (`fprog run --inject`), each with whether its one
    /// sample has been spoiled (`ft-nan`, `ft-spike`).
    faults: Vec<(Injection, bool)>,
    /// The noise's standard deviation on each component (`noise`, and
    /// `noise * torque_noise_ratio` on the torques).
    sigma: Six,
    /// Whether the tool tip is the sensor's origin, and each gauge
    /// channel's bound for [`ForceSensor::saturate`]'s shortcut.
    tip_at_origin: bool,
    within: Six,
}

/// The axes of base: the decoupled robot's sensor keeps them.
pub const BASE_AXES: Matrix3<f64> = Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0);

/// The bound a sample's component is held to in
/// [`ForceSensor::saturate`]'s shortcut for a gauge channel of `range`:
/// below it the component and the gauge are finite and within range. The
/// range itself, at most `f64::MAX` (an infinite range bounds only the
/// finite); -1, which nothing is within, for a range that is negative or
/// NaN (the general path decides those as before).
fn shortcut_bound(range: f64) -> f64 {
    if range >= 0.0 {
        range.min(f64::MAX)
    } else {
        -1.0
    }
}

impl ForceSensor {
    /// A sensor at rest reading zero.
    pub fn new(config: ForceSensorConfig) -> ForceSensor {
        let schedule = Schedule::new(config.period_ticks, config.delay_ticks);
        ForceSensor {
            config,
            channel: Channel::new(config.bandwidth, config.tick, &schedule, [0.0; 6]),
            offset: Channel::new(config.bandwidth, config.tick, &schedule, [0.0; 6]),
            offset_active: config.has_offset(),
            ticks: 0,
            schedule,
            rng: ChaCha8Rng::seed_from_u64(config.seed),
            fresh: false,
            saturated: false,
            faults: Vec::new(),
            sigma: core::array::from_fn(|i| {
                if i < 3 {
                    config.noise
                } else {
                    config.noise * config.torque_noise_ratio
                }
            }),
            tip_at_origin: config.tip == [0.0; 3],
            within: core::array::from_fn(|i| {
                shortcut_bound(if i < 3 {
                    config.range
                } else {
                    config.torque_range
                })
            }),
        }
    }

    /// Injects the sensor faults among `faults` (the others are ignored).
    pub fn inject(&mut self, faults: &[Injection]) {
        self.faults = faults
            .iter()
            .filter(|f| f.kind.is_sensor())
            .map(|f| (*f, false))
            .collect();
    }

    /// What the injected faults do to the sample taken at `t` (s): whether
    /// it is dropped or frozen, the force added along the tool's z, and
    /// whether its z force is lost (NaN).
    fn faults_at(&mut self, t: f64) -> (bool, bool, f64, bool) {
        let (mut dropped, mut frozen, mut added, mut nan) = (false, false, 0.0, false);
        for (f, spent) in &mut self.faults {
            let started = t >= f.at - 1e-12;
            match f.kind {
                FaultKind::FtDropout => dropped |= f.active(t),
                FaultKind::FtStuck => frozen |= f.active(t),
                FaultKind::FtBias if started => added += f.value,
                FaultKind::FtSpike if started && !*spent => {
                    *spent = true;
                    added += f.value;
                }
                FaultKind::FtNan if started && !*spent => {
                    *spent = true;
                    nan = true;
                }
                _ => {}
            }
        }
        (dropped, frozen, added, nan)
    }

    /// Advances one tick with the true contact wrench `contact` and the
    /// weight of the load `load` (both in base, at the tool tip), the
    /// sensor's axes turned by `rotation` (sensor to base).
    ///
    /// Every tick filters; a tick whose value a sample will read keeps it,
    /// and a sample tick samples ([`ForceSensor::sample`], out of line).
    #[inline(always)]
    pub fn tick(&mut self, contact: &Six, load: &Six, rotation: &Matrix3<f64>) {
        self.advance(contact, load, rotation, false);
    }

    /// [`ForceSensor::tick`] of the decoupled robot's sensor: no load, its
    /// axes those of base. Inlined into the simulation's tick, where the
    /// load of zero drops out, and its samples may take
    /// [`ForceSensor::saturate`]'s shortcut.
    #[inline(always)]
    pub fn tick_in_base(&mut self, contact: &Six) {
        self.advance(contact, &[0.0; 6], &BASE_AXES, true);
    }

    /// [`ForceSensor::tick`]; `in_base`: `rotation` is [`BASE_AXES`].
    #[inline(always)]
    fn advance(&mut self, contact: &Six, load: &Six, rotation: &Matrix3<f64>, in_base: bool) {
        self.channel.filter(contact);
        if !self.offset_active && load.iter().any(|v| *v != 0.0) {
            self.offset_active = true;
        }
        if self.offset_active {
            self.filter_offset(load, rotation);
        }
        let due = self.schedule.advance();
        if let Some(slot) = due.store {
            self.channel.store(slot);
            if self.offset_active {
                self.offset.store(slot);
            }
        }
        if let Some(slot) = due.sample {
            self.sample(slot, rotation, in_base);
        }
        self.ticks += 1;
    }

    /// Filters the load's weight, bias and drift of this tick, in the
    /// sensor's axes at the tool tip.
    fn filter_offset(&mut self, load: &Six, rotation: &Matrix3<f64>) {
        let own = to_tip(&self.gauge_offset(), &self.config.tip);
        let weight = turn(&rotation.transpose(), load);
        let total: Six = core::array::from_fn(|i| weight[i] + own[i]);
        self.offset.filter(&total);
    }

    /// Takes the sample of this tick from the values kept in `slot`: the
    /// contact wrench with noise, the offsets turned into base with the
    /// wrist as it is now, the injected faults, saturation. `in_base`:
    /// `rotation` is [`BASE_AXES`].
    #[inline(never)]
    fn sample(&mut self, slot: usize, rotation: &Matrix3<f64>, in_base: bool) {
        // six draws for every sample, dropped, frozen or out of contact
        // alike, so that the noise sequence does not depend on when
        // contact begins or on the faults
        let z: Six = core::array::from_fn(|_| StandardNormal.sample(&mut self.rng));
        let (dropped, frozen, added, nan) = if !self.faults.is_empty() {
            self.faults_at(self.ticks as f64 * self.config.tick)
        } else {
            (false, false, 0.0, false)
        };
        if dropped || frozen {
            // a dropped sample never comes; a frozen one comes unchanged
            self.fresh |= frozen;
            return;
        }
        let delayed = self.channel.delayed(slot);
        let mut sample = if delayed.iter().any(|v| *v != 0.0) {
            core::array::from_fn(|i| delayed[i] + self.sigma[i] * z[i])
        } else {
            // out of contact the sensor is quiet: every component is a
            // zero, and a zero plus the noise of 0.0 is +0
            [0.0; 6]
        };
        if self.offset_active {
            let offset = turn(rotation, &self.offset.delayed(slot));
            for (s, o) in sample.iter_mut().zip(&offset) {
                *s += o;
            }
        }
        if added != 0.0 {
            let z = rotation.column(2);
            for k in 0..3 {
                sample[k] += added * z[k];
            }
        }
        (self.channel.held, self.saturated) = self.saturate(&sample, rotation, in_base);
        if nan {
            self.channel.held[2] = f64::NAN;
        }
        self.fresh = true;
    }

    /// Starts the sensor as if it had been on, at rest, before the run:
    /// its filter and dead time full of the present weight and bias (there
    /// is no contact at the start), and that as its held sample.
    pub fn settle(&mut self, load: &Six, rotation: &Matrix3<f64>) {
        let own = to_tip(&self.gauge_offset(), &self.config.tip);
        let weight = turn(&rotation.transpose(), load);
        let total: Six = core::array::from_fn(|i| weight[i] + own[i]);
        if total.iter().all(|v| *v == 0.0) {
            return;
        }
        self.offset_active = true;
        self.offset.lag = total;
        for slot in &mut self.offset.slots {
            *slot = total;
        }
        (self.channel.held, self.saturated) =
            self.saturate(&turn(rotation, &total), rotation, false);
    }

    /// Bias plus drift now, at the sensor's origin in its axes.
    fn gauge_offset(&self) -> Six {
        let t = self.ticks as f64 * self.config.tick;
        core::array::from_fn(|i| self.config.bias[i] + self.config.drift[i] * t)
    }

    /// Clips every gauge channel (at the sensor's origin, in its axes) to
    /// the range; a sample within range is returned as it is. Also whether
    /// it was clipped. `in_base`: `rotation` is [`BASE_AXES`].
    ///
    /// The shortcut: with the sensor's axes those of base and the tool tip
    /// at its origin, each gauge of a sample whose components are all
    /// finite has its component's magnitude (turning by the identity and
    /// referring to the origin add only products of 0 with finite
    /// values, which can change a zero's sign and nothing else), so a
    /// sample whose every component is within [`shortcut_bound`] is
    /// within range, as the general path would find.
    fn saturate(&self, sample: &Six, rotation: &Matrix3<f64>, in_base: bool) -> (Six, bool) {
        if in_base && self.tip_at_origin {
            let within = sample
                .iter()
                .zip(&self.within)
                .fold(true, |all, (v, bound)| all & (v.abs() <= *bound));
            if within {
                return (*sample, false);
            }
        }
        let c = &self.config;
        let gauges = to_sensor(sample, rotation, &c.tip);
        let limit = |i: usize| if i < 3 { c.range } else { c.torque_range };
        if gauges.iter().enumerate().all(|(i, v)| v.abs() <= limit(i)) {
            return (*sample, false);
        }
        let clipped: Six = core::array::from_fn(|i| gauges[i].clamp(-limit(i), limit(i)));
        (to_base(&clipped, rotation, &c.tip), true)
    }

    /// Whether the held sample was clipped at the sensor's range (a gauge
    /// channel beyond it): the reading is then not the wrench.
    pub fn saturated(&self) -> bool {
        self.saturated
    }
    /// The held sample.
    pub fn reading(&self) -> Six {
        self.channel.held
    }

    /// True once after each new sample: clears the flag.
    pub fn take_fresh(&mut self) -> bool {
        core::mem::take(&mut self.fresh)
    }
}

/// A wrench `[force; torque]` turned by `rotation`.
fn turn(rotation: &Matrix3<f64>, w: &Six) -> Six {
    let f = rotation * Vector3::new(w[0], w[1], w[2]);
    let t = rotation * Vector3::new(w[3], w[4], w[5]);
    [f[0], f[1], f[2], t[0], t[1], t[2]]
}

/// A wrench at the sensor's origin referred to the tool tip at `tip` (same
/// axes): the torque at the tip is the torque at the origin minus
/// `tip × force`.
fn to_tip(w: &Six, tip: &[f64; 3]) -> Six {
    let f = Vector3::new(w[0], w[1], w[2]);
    let t = Vector3::new(w[3], w[4], w[5]) - Vector3::from(*tip).cross(&f);
    [w[0], w[1], w[2], t[0], t[1], t[2]]
}

/// The inverse of [`to_tip`].
fn to_origin(w: &Six, tip: &[f64; 3]) -> Six {
    let f = Vector3::new(w[0], w[1], w[2]);
    let t = Vector3::new(w[3], w[4], w[5]) + Vector3::from(*tip).cross(&f);
    [w[0], w[1], w[2], t[0], t[1], t[2]]
}

/// A wrench at the sensor's origin in its axes, as read at the tool tip in base.
fn to_base(w: &Six, rotation: &Matrix3<f64>, tip: &[f64; 3]) -> Six {
    turn(rotation, &to_tip(w, tip))
}

/// The inverse of [`to_base`].
fn to_sensor(w: &Six, rotation: &Matrix3<f64>, tip: &[f64; 3]) -> Six {
    to_origin(&turn(&rotation.transpose(), w), tip)
}

/// Parameters of a distance sensor, in ticks.
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct DistanceSensorConfig {
    /// Sample period in ticks.
    pub period_ticks: u32,
    /// Dead time in ticks.
    pub delay_ticks: u32,
    /// Largest distance it reads (m); farther, or no surface, reads this.
    pub range: f64,
    /// Standard deviation of the noise (m).
    pub noise: f64,
    /// Seed of the noise generator.
    pub seed: u64,
}

/// A distance sensor along the tool's z axis.
#[derive(Clone, Debug)]
pub struct DistanceSensor {
    config: DistanceSensorConfig,
    channel: Channel<1>,
    schedule: Schedule,
    rng: ChaCha8Rng,
}

impl DistanceSensor {
    /// A sensor reading its range until its first sample.
    pub fn new(config: DistanceSensorConfig) -> DistanceSensor {
        let schedule = Schedule::new(config.period_ticks, config.delay_ticks);
        DistanceSensor {
            config,
            channel: Channel::new(None, 1.0, &schedule, [config.range]),
            schedule,
            rng: ChaCha8Rng::seed_from_u64(config.seed),
        }
    }

    /// Advances one tick with the true distance (`None`: nothing in front).
    pub fn tick(&mut self, distance: Option<f64>) {
        let d = distance.map_or(self.config.range, |d| d.min(self.config.range));
        self.channel.filter(&[d]);
        let due = self.schedule.advance();
        if let Some(slot) = due.store {
            self.channel.store(slot);
        }
        if let Some(slot) = due.sample {
            let delayed = self.channel.delayed(slot);
            let noise = if self.config.noise > 0.0 {
                let z: f64 = StandardNormal.sample(&mut self.rng);
                self.config.noise * z
            } else {
                0.0
            };
            self.channel.held = [(delayed[0] + noise).clamp(0.0, self.config.range)];
        }
    }

    /// The held sample (m).
    pub fn reading(&self) -> f64 {
        self.channel.held[0]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ideal(period: u32, delay: u32) -> ForceSensor {
        ForceSensor::new(ForceSensorConfig {
            period_ticks: period,
            delay_ticks: delay,
            tick: 0.001,
            bandwidth: None,
            noise: 0.0,
            torque_noise_ratio: 0.1,
            range: 1e9,
            torque_range: 1e9,
            bias: [0.0; 6],
            drift: [0.0; 6],
            tip: [0.0; 3],
            seed: 1,
        })
    }

    /// The slots of a schedule hand every sample what a delay line of a
    /// value per tick would: dead times shorter than, equal to and many
    /// times the period, and none.
    #[test]
    fn the_schedule_delivers_what_a_delay_line_of_every_tick_would() {
        for period in 1..=9 {
            for delay in 0..=25 {
                let mut schedule = Schedule::new(period, delay);
                let mut channel = Channel::<1>::new(Some(50.0), 0.001, &schedule, [-1.0]);
                let (pole, mut lag) = (channel.pole, 0.0);
                let mut line = vec![-1.0; delay as usize];
                let mut head = 0;
                for t in 0..200u32 {
                    let u = [f64::from(t * 7919 % 101)];
                    channel.filter(&u);
                    lag = pole * lag + (1.0 - pole) * u[0];
                    let out = if line.is_empty() {
                        lag
                    } else {
                        let out = line[head];
                        line[head] = lag;
                        head = (head + 1) % line.len();
                        out
                    };
                    let due = schedule.advance();
                    if let Some(slot) = due.store {
                        channel.store(slot);
                    }
                    assert_eq!(
                        due.sample.is_some(),
                        t % period == 0,
                        "{period} {delay} {t}"
                    );
                    if let Some(slot) = due.sample {
                        let delayed = channel.delayed(slot)[0];
                        assert_eq!(delayed.to_bits(), out.to_bits(), "{period} {delay} {t}");
                    }
                }
            }
        }
    }

    #[test]
    fn dead_time_and_hold() {
        let mut s = ideal(7, 10);
        let mut readings = Vec::new();
        for _ in 0..30 {
            s.tick(
                &[1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                &[0.0; 6],
                &Matrix3::identity(),
            );
            readings.push(s.reading()[0]);
        }
        // The step enters at tick 0 and leaves the delay line at tick 10;
        // the sampler looks at ticks 0, 7, 14, 21, 28.
        let first = readings.iter().position(|&r| r == 1.0).unwrap();
        assert_eq!(first, 14);
    }

    #[test]
    fn noise_is_seeded() {
        let run = || {
            let mut s = ForceSensor::new(ForceSensorConfig {
                noise: 1.5,
                ..ideal(1, 0).config
            });
            (0..100)
                .map(|_| {
                    s.tick(
                        &[0.0, 0.0, 10.0, 0.0, 0.0, 0.0],
                        &[0.0; 6],
                        &Matrix3::identity(),
                    );
                    s.reading()[2] - 10.0
                })
                .collect::<Vec<_>>()
        };
        assert_eq!(run(), run());
        let v = run();
        let sd = (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
        assert!(sd > 1.0 && sd < 2.0, "{sd}");
    }

    #[test]
    fn quiet_out_of_contact() {
        let mut s = ForceSensor::new(ForceSensorConfig {
            noise: 1.5,
            ..ideal(1, 0).config
        });
        for _ in 0..100 {
            s.tick(&[0.0; 6], &[0.0; 6], &Matrix3::identity());
            assert_eq!(s.reading(), [0.0; 6]);
        }
    }

    #[test]
    fn bias_turns_with_the_wrist_and_drift_grows_at_its_rate() {
        let mut s = ForceSensor::new(ForceSensorConfig {
            bias: [1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            drift: [0.0, 0.0, 0.5, 0.0, 0.0, 0.0],
            ..ideal(1, 0).config
        });
        // sensor x along base y, sensor z along base z
        let r = Matrix3::new(0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0);
        for _ in 0..=2000 {
            s.tick(&[0.0; 6], &[0.0; 6], &r);
        }
        // the sample of tick 2000 (t = 2 s): drift 0.5 N/s * 2 s along z
        let w = s.reading();
        assert!((w[0]).abs() < 1e-12 && (w[1] - 1.0).abs() < 1e-12, "{w:?}");
        assert!((w[2] - 1.0).abs() < 1e-12, "{w:?}");
    }

    #[test]
    fn a_settled_sensor_reads_its_bias_and_the_weight_from_the_start() {
        let mut s = ForceSensor::new(ForceSensorConfig {
            bias: [0.5, 0.0, 0.0, 0.0, 0.0, 0.0],
            ..ideal(7, 10).config
        });
        let weight = [0.0, 0.0, 19.62, 0.0, 0.0, 0.0];
        s.settle(&weight, &Matrix3::identity());
        let start = s.reading();
        assert_eq!(start, [0.5, 0.0, 19.62, 0.0, 0.0, 0.0]);
        // and it stays there: the dead time and the filter are full
        for _ in 0..30 {
            s.tick(&[0.0; 6], &weight, &Matrix3::identity());
            assert!(s
                .reading()
                .iter()
                .zip(&start)
                .all(|(a, b)| (a - b).abs() < 1e-12));
        }
    }

    #[test]
    fn a_force_bias_at_the_origin_reads_a_torque_at_the_tip() {
        let mut s = ForceSensor::new(ForceSensorConfig {
            bias: [2.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            tip: [0.0, 0.0, 0.2],
            ..ideal(1, 0).config
        });
        s.tick(&[0.0; 6], &[0.0; 6], &Matrix3::identity());
        // torque at the tip = torque at the origin - tip x force
        //                   = -(0, 0, 0.2) x (2, 0, 0) = -(0, 0.4, 0)
        let w = s.reading();
        assert!(
            (w[4] + 0.4).abs() < 1e-12 && w[3] == 0.0 && w[5] == 0.0,
            "{w:?}"
        );
    }

    /// `saturate`'s shortcut for a sensor in base axes with its tip at its
    /// origin returns what the general path does, to the bit: samples
    /// within, at and beyond the ranges, zeros of both signs, infinities,
    /// NaNs and subnormals, for finite, zero and infinite ranges.
    #[test]
    fn the_saturation_shortcut_is_the_general_path_to_the_bit() {
        let special = [
            0.0,
            -0.0,
            1.0,
            -64.9,
            65.0,
            -65.0,
            65.000_000_000_000_01,
            5.0,
            -5.000_000_000_000_001,
            1e300,
            f64::MIN_POSITIVE / 4.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        for (range, torque_range) in [(65.0, 5.0), (f64::INFINITY, f64::INFINITY), (0.0, -0.0)] {
            let s = ForceSensor::new(ForceSensorConfig {
                range,
                torque_range,
                ..ideal(1, 0).config
            });
            let mut shortcuts = 0;
            for k in 0..20_000usize {
                let sample: Six = core::array::from_fn(|i| {
                    let limit = if i < 3 { range } else { torque_range };
                    let limit = if limit.is_infinite() { 1e3 } else { limit };
                    let u = ((k * 7919 + i * 104_729) % 2001) as f64 / 1000.0 - 1.0;
                    if k % 5 == 0 && i == (k / 5) % 6 {
                        special[(k / 30) % special.len()]
                    } else {
                        u * [0.5, 0.99, 1.0, 1.01][k % 4] * limit
                    }
                });
                let (fast, fast_clipped) = s.saturate(&sample, &BASE_AXES, true);
                let (general, clipped) = s.saturate(&sample, &BASE_AXES, false);
                assert_eq!(
                    fast.map(f64::to_bits),
                    general.map(f64::to_bits),
                    "{sample:?}"
                );
                assert_eq!(fast_clipped, clipped, "{sample:?}");
                let within = sample.iter().zip(&s.within).all(|(v, b)| v.abs() <= *b);
                shortcuts += usize::from(within);
            }
            // both outcomes are exercised
            assert!(shortcuts > 1000 && shortcuts < 19_900, "{shortcuts}");
        }
    }

    #[test]
    fn saturation_clips_the_gauges_in_the_sensor_frame() {
        let mut s = ForceSensor::new(ForceSensorConfig {
            range: 65.0,
            torque_range: 5.0,
            tip: [0.0, 0.0, 0.2],
            ..ideal(1, 0).config
        });
        // tool pointing down (sensor z along -z of base): pressing 100 N
        // down is 100 N along the sensor's +z, clipped to 65 N
        let r = Matrix3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0);
        s.tick(&[0.0, 0.0, -100.0, 0.0, 0.0, 0.0], &[0.0; 6], &r);
        assert_eq!(s.reading()[2], -65.0);
        // 30 N sideways at the tip: 6 Nm at the origin, clipped to 5 Nm,
        // which reads as 1 Nm at the tip
        s.tick(&[30.0, 0.0, 0.0, 0.0, 0.0, 0.0], &[0.0; 6], &r);
        let w = s.reading();
        assert!((w[0] - 30.0).abs() < 1e-12, "{w:?}");
        assert!((w[4] - 1.0).abs() < 1e-12, "{w:?}");
        // within range a sample is untouched
        s.tick(&[10.0, 0.0, -20.0, 0.0, 0.0, 0.0], &[0.0; 6], &r);
        assert_eq!(s.reading(), [10.0, 0.0, -20.0, 0.0, 0.0, 0.0]);
    }
}
