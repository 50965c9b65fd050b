//! Simulated sensors, advanced on the simulation's fine tick: the wrist
//! force-torque sensor (first-order bandwidth, dead time, sample-and-hold at
//! its own period, Gaussian noise, saturation at its range; paper eq. 6 and
//! section 10) and the distance sensor.
//!
//! Buffers are sized in `new`; `tick` allocates nothing. Noise comes from a
//! seeded ChaCha generator, so a run is the same on every machine.

use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::control::Six;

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
    /// Seed of the noise generator.
    pub seed: u64,
}

/// A sensor whose output is a held sample of a delayed, filtered signal.
#[derive(Clone, Debug)]
struct Channel<const N: usize> {
    pole: f64,
    lag: [f64; N],
    ring: Vec<[f64; N]>,
    head: usize,
    held: [f64; N],
}

impl<const N: usize> Channel<N> {
    fn new(bandwidth: Option<f64>, tick: f64, delay_ticks: u32) -> Self {
        Channel {
            pole: bandwidth.map_or(0.0, |a| (-a * tick).exp()),
            lag: [0.0; N],
            ring: vec![[0.0; N]; delay_ticks as usize],
            head: 0,
            held: [0.0; N],
        }
    }

    /// Advances one tick with the true signal `u`; returns the delayed,
    /// filtered value available now.
    fn tick(&mut self, u: &[f64; N]) -> [f64; N] {
        for (l, x) in self.lag.iter_mut().zip(u) {
            *l = self.pole * *l + (1.0 - self.pole) * x;
        }
        if self.ring.is_empty() {
            return self.lag;
        }
        let out = self.ring[self.head];
        self.ring[self.head] = self.lag;
        self.head = (self.head + 1) % self.ring.len();
        out
    }
}

/// The wrist force-torque sensor.
#[derive(Clone, Debug)]
pub struct ForceSensor {
    config: ForceSensorConfig,
    channel: Channel<6>,
    ticks: u64,
    rng: ChaCha8Rng,
    fresh: bool,
}

impl ForceSensor {
    /// A sensor at rest reading zero.
    pub fn new(config: ForceSensorConfig) -> ForceSensor {
        ForceSensor {
            config,
            channel: Channel::new(config.bandwidth, config.tick, config.delay_ticks),
            ticks: 0,
            rng: ChaCha8Rng::seed_from_u64(config.seed),
            fresh: false,
        }
    }

    /// Advances one tick with the true wrench `w` (in the sensor's frame).
    pub fn tick(&mut self, w: &Six) {
        let delayed = self.channel.tick(w);
        if self.ticks % u64::from(self.config.period_ticks.max(1)) == 0 {
            let in_contact = delayed.iter().any(|v| *v != 0.0);
            let c = &self.config;
            for (i, v) in delayed.iter().enumerate() {
                let (sigma, range) = if i < 3 {
                    (c.noise, c.range)
                } else {
                    (c.noise * c.torque_noise_ratio, c.torque_range)
                };
                // draw every sample, so that the noise sequence does not
                // depend on when contact begins
                let z: f64 = StandardNormal.sample(&mut self.rng);
                let noise = if in_contact { sigma * z } else { 0.0 };
                self.channel.held[i] = (v + noise).clamp(-range, range);
            }
            self.fresh = true;
        }
        self.ticks += 1;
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
    ticks: u64,
    rng: ChaCha8Rng,
}

impl DistanceSensor {
    /// A sensor reading its range until its first sample.
    pub fn new(config: DistanceSensorConfig) -> DistanceSensor {
        let mut channel = Channel::new(None, 1.0, config.delay_ticks);
        channel.held = [config.range];
        for slot in &mut channel.ring {
            *slot = [config.range];
        }
        DistanceSensor {
            config,
            channel,
            ticks: 0,
            rng: ChaCha8Rng::seed_from_u64(config.seed),
        }
    }

    /// Advances one tick with the true distance (`None`: nothing in front).
    pub fn tick(&mut self, distance: Option<f64>) {
        let d = distance.map_or(self.config.range, |d| d.min(self.config.range));
        let delayed = self.channel.tick(&[d]);
        if self.ticks % u64::from(self.config.period_ticks.max(1)) == 0 {
            let noise = if self.config.noise > 0.0 {
                let z: f64 = StandardNormal.sample(&mut self.rng);
                self.config.noise * z
            } else {
                0.0
            };
            self.channel.held = [(delayed[0] + noise).clamp(0.0, self.config.range)];
        }
        self.ticks += 1;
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
            seed: 1,
        })
    }

    #[test]
    fn dead_time_and_hold() {
        let mut s = ideal(7, 10);
        let mut readings = Vec::new();
        for _ in 0..30 {
            s.tick(&[1.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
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
                    s.tick(&[0.0, 0.0, 10.0, 0.0, 0.0, 0.0]);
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
            s.tick(&[0.0; 6]);
            assert_eq!(s.reading(), [0.0; 6]);
        }
    }
}
