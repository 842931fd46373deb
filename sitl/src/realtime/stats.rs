//! Loop statistics: the histogram of the real-time loop's period (mean, p99, max, overruns) and
//! the `--stats` report lines. May use the transport's link counters and the signing counters.

use crate::mavlink::signing::SigningStats;
use crate::mavlink::transport::LinkReport;

/// Loop period statistics.
#[derive(Clone, Debug, Default)]
pub struct LoopStats {
    histogram_us: Vec<u64>,
    count: u64,
    sum_s: f64,
    max_s: f64,
    /// Ticks whose period exceeded twice the nominal one.
    pub overruns: u64,
}

impl LoopStats {
    /// Record one measured period `period_s` against the nominal `nominal_s` (both s).
    pub fn record(&mut self, period_s: f64, nominal_s: f64) {
        if self.histogram_us.is_empty() {
            self.histogram_us = vec![0; 20_001];
        }
        let us = ((period_s * 1e6) as usize).min(20_000);
        self.histogram_us[us] += 1;
        self.count += 1;
        self.sum_s += period_s;
        self.max_s = self.max_s.max(period_s);
        if period_s > 2.0 * nominal_s {
            self.overruns += 1;
        }
    }

    /// (mean, p99, max) period, s (p99 at 1 us resolution, capped at 20 ms).
    pub fn summary(&self) -> (f64, f64, f64) {
        if self.count == 0 {
            return (0.0, 0.0, 0.0);
        }
        let target = (self.count as f64 * 0.99).ceil() as u64;
        let mut acc = 0;
        let mut p99 = 0.0;
        for (us, n) in self.histogram_us.iter().enumerate() {
            acc += n;
            if acc >= target {
                p99 = us as f64 * 1e-6;
                break;
            }
        }
        (self.sum_s / self.count as f64, p99, self.max_s)
    }
}

/// Print the `--stats` lines: loop periods (us), then the link counters, queue depths
/// (now / high-water / bound) and drops, and peers, summed over `links`.
pub fn report(stats: &LoopStats, links: impl Iterator<Item = LinkReport>, nominal_s: f64) {
    println!("{}", format_report(stats, links, nominal_s));
}

/// The `--stats` text (two lines, no trailing newline).
pub fn format_report(
    stats: &LoopStats,
    links: impl Iterator<Item = LinkReport>,
    nominal_s: f64,
) -> String {
    let (mean, p99, max) = stats.summary();
    let mut r = LinkReport::default();
    for l in links {
        r.add(&l);
    }
    let [datagrams, frames, malformed, foreign, tx] = r.counters;
    let q = |s: crate::mavlink::transport::queues::QueueSnapshot| {
        format!(
            "{}/{}/{} dropped {}",
            s.depth, s.high_water, s.capacity, s.dropped
        )
    };
    format!(
        "loop: nominal {:.0} us, mean {:.1} us, p99 {:.0} us, max {:.0} us, overruns {} | link: rx {datagrams} datagrams, {frames} frames, {malformed} malformed, {foreign} foreign, tx {tx} frames\n\
         bounds: capped {} frames, rate-limited {}, refused {} | queues (now/high/bound): in {}, replies {}, telemetry {} | peers: {} now, {} adopted, {} expired, {} evicted, {} refused",
        nominal_s * 1e6,
        mean * 1e6,
        p99 * 1e6,
        max * 1e6,
        stats.overruns,
        r.frames_capped,
        r.rate_limited,
        r.refused_frames,
        q(r.inbound),
        q(r.replies),
        q(r.telemetry),
        r.peers_now,
        r.peers.adopted,
        r.peers.expired,
        r.peers.evicted,
        r.peers.refused,
    )
}

/// CPU time this process has used (user + system, all threads), s, from `/proc/self/stat`
/// (clock ticks of the Linux ABI's USER_HZ = 100); `None` where that file is missing.
pub fn process_cpu_s() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the parenthesised command name: state is field 3, utime 14, stime 15.
    let rest = text.get(text.rfind(')')? + 1..)?;
    let f: Vec<&str> = rest.split_whitespace().collect();
    let utime: f64 = f.get(11)?.parse().ok()?;
    let stime: f64 = f.get(12)?.parse().ok()?;
    Some((utime + stime) / 100.0)
}

/// The `--stats` timing line: ticks later than one period past their deadline (count and %),
/// resyncs, sim/wall ratio, and CPU (% of one core, whole process and per vehicle) over
/// `wall_s` of wall time and `cpu_s` of CPU time.
pub fn format_timing(
    ticks: u64,
    late_ticks: u64,
    resyncs: u64,
    sim_s: f64,
    wall_s: f64,
    cpu_s: Option<f64>,
    vehicles: usize,
) -> String {
    let pct = |a: f64, b: f64| if b > 0.0 { 100.0 * a / b } else { 0.0 };
    let cpu = match cpu_s {
        Some(c) => format!(
            "cpu {:.1} % of one core, {:.3} % per vehicle",
            pct(c, wall_s),
            pct(c, wall_s) / vehicles.max(1) as f64
        ),
        None => "cpu n/a".into(),
    };
    format!(
        "timing: {ticks} ticks, late > 1 period {late_ticks} ({:.2} %), resyncs {resyncs} | sim/wall {:.3} | {cpu}",
        pct(late_ticks as f64, ticks as f64),
        if wall_s > 0.0 { sim_s / wall_s } else { 0.0 }
    )
}

/// Where the `--stats` timing line starts counting: wall clock and process CPU time.
#[derive(Clone, Copy, Debug)]
pub struct TimingStart {
    wall: std::time::Instant,
    cpu_s: Option<f64>,
}

impl TimingStart {
    /// Now.
    pub fn now() -> Self {
        Self {
            wall: std::time::Instant::now(),
            cpu_s: process_cpu_s(),
        }
    }

    /// The timing line ([`format_timing`]) from the start until now, `sim_s` simulated seconds
    /// and `ticks` ticks later (`late_ticks` of them late by more than one period).
    pub fn line(
        &self,
        ticks: u64,
        late_ticks: u64,
        resyncs: u64,
        sim_s: f64,
        vehicles: usize,
    ) -> String {
        let cpu = process_cpu_s().zip(self.cpu_s).map(|(now, t0)| now - t0);
        let wall_s = self.wall.elapsed().as_secs_f64();
        format_timing(ticks, late_ticks, resyncs, sim_s, wall_s, cpu, vehicles)
    }
}

/// Print the `--stats` signing line: the signing counters summed over `links`.
pub fn report_signing<'a>(links: impl Iterator<Item = &'a SigningStats>) {
    let mut c = [0u64; 5];
    for l in links {
        for (a, b) in c.iter_mut().zip(l.snapshot()) {
            *a += b;
        }
    }
    println!(
        "signing: dropped {} unsigned, {} bad signature, {} replayed | accepted {} unsigned (allowed list) | {} keys installed",
        c[0], c[1], c[2], c[3], c[4]
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mavlink::transport::queues::QueueSnapshot;

    #[test]
    fn summary_mean_p99_max_and_overruns() {
        let mut s = LoopStats::default();
        assert_eq!(s.summary(), (0.0, 0.0, 0.0));
        for _ in 0..99 {
            s.record(0.001, 0.001);
        }
        s.record(0.005, 0.001);
        let (mean, p99, max) = s.summary();
        assert!((mean - 0.00104).abs() < 1e-9, "{mean}");
        assert!((p99 - 0.001).abs() < 1e-9, "{p99}");
        assert_eq!(max, 0.005);
        assert_eq!(s.overruns, 1);
        // Periods beyond the histogram are capped at 20 ms for p99 but not for max.
        for _ in 0..100 {
            s.record(0.5, 0.001);
        }
        let (_, p99, max) = s.summary();
        assert!((p99 - 0.02).abs() < 1e-9 && max == 0.5);
    }

    #[test]
    fn timing_line_gives_late_percent_and_cpu_per_vehicle() {
        let t = format_timing(1000, 5, 0, 1.0, 1.0, Some(0.5), 200);
        assert!(t.contains("late > 1 period 5 (0.50 %)"), "{t}");
        assert!(
            t.contains("cpu 50.0 % of one core, 0.250 % per vehicle"),
            "{t}"
        );
        assert!(t.contains("sim/wall 1.000"), "{t}");
        let cpu = process_cpu_s().expect("/proc/self/stat");
        assert!(cpu >= 0.0 && cpu.is_finite());
    }

    #[test]
    fn report_prints_queue_depths_and_drops_summed_over_links() {
        let a = LinkReport {
            counters: [1, 2, 3, 4, 5],
            rate_limited: 7,
            telemetry: QueueSnapshot {
                depth: 0,
                high_water: 9,
                dropped: 11,
                capacity: 1024,
            },
            ..Default::default()
        };
        let mut b = a;
        b.telemetry.high_water = 3;
        let text = format_report(&LoopStats::default(), [a, b].into_iter(), 0.001);
        assert!(text.contains("rx 2 datagrams, 4 frames"), "{text}");
        assert!(text.contains("rate-limited 14"), "{text}");
        assert!(text.contains("telemetry 0/9/1024 dropped 22"), "{text}");
    }
}
