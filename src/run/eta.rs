//! The run's ETA. Each job's estimate ([`super::job::Work::estimated_seconds`]) is a guess
//! for this machine; as jobs finish, the time they took over the time they were estimated
//! at corrects every job of the same kind still to come (and, until a kind has finished
//! one, the ratio over all kinds does), and the corrected jobs are laid out on the workers
//! in plan order, so that the ETA moves steadily and the run's tail is counted as it runs.

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

pub struct Eta {
    workers: usize,
    begun: Instant,
    jobs: BTreeMap<usize, JobClock>,
}

struct JobClock {
    class: String,
    estimate: f64,
    started: Option<Instant>,
    took: Option<f64>,
}

impl Eta {
    pub fn new(workers: usize) -> Eta {
        Eta {
            workers: workers.max(1),
            begun: Instant::now(),
            jobs: BTreeMap::new(),
        }
    }

    /// A job to do, of kind `class`, estimated at `estimate` seconds.
    pub fn add(&mut self, job: usize, class: String, estimate: f64) {
        self.jobs.insert(
            job,
            JobClock {
                class,
                estimate: estimate.max(0.0),
                started: None,
                took: None,
            },
        );
    }

    pub fn start(&mut self, job: usize) {
        self.start_at(job, Instant::now());
    }

    pub fn finish(&mut self, job: usize) {
        self.finish_at(job, Instant::now());
    }

    fn start_at(&mut self, job: usize, at: Instant) {
        if let Some(j) = self.jobs.get_mut(&job) {
            j.started = Some(at);
        }
    }

    fn finish_at(&mut self, job: usize, at: Instant) {
        if let Some(j) = self.jobs.get_mut(&job) {
            let started = j.started.unwrap_or(at);
            j.took = Some(at.duration_since(started).as_secs_f64());
        }
    }

    pub fn done(&self) -> usize {
        self.jobs.values().filter(|j| j.took.is_some()).count()
    }

    pub fn elapsed(&self) -> Duration {
        self.begun.elapsed()
    }

    /// The time the jobs not finished yet will take from now.
    pub fn remaining(&self) -> Duration {
        self.remaining_at(Instant::now())
    }

    /// Measured over estimated time of the finished jobs of `class` (None: none finished).
    fn ratio(&self, class: Option<&str>) -> Option<f64> {
        let (took, estimate) = self
            .jobs
            .values()
            .filter(|j| class.is_none_or(|c| j.class == c) && j.estimate > 0.0)
            .filter_map(|j| j.took.map(|t| (t, j.estimate)))
            .fold((0.0, 0.0), |(a, b), (t, e)| (a + t, b + e));
        (estimate > 0.0).then(|| took / estimate)
    }

    fn remaining_at(&self, now: Instant) -> Duration {
        let overall = self.ratio(None).unwrap_or(1.0);
        let mut lanes = vec![0.0_f64; self.workers];
        // Running jobs first, each on its own worker, then the rest in plan order on the
        // worker that frees up first.
        let mut rest = Vec::new();
        let mut lane = 0;
        for j in self.jobs.values().filter(|j| j.took.is_none()) {
            let cost = j.estimate * self.ratio(Some(&j.class)).unwrap_or(overall);
            match j.started {
                Some(s) if lane < lanes.len() => {
                    lanes[lane] = (cost - now.duration_since(s).as_secs_f64()).max(0.0);
                    lane += 1;
                }
                _ => rest.push(cost),
            }
        }
        for cost in rest {
            let free = lanes
                .iter_mut()
                .min_by(|a, b| a.total_cmp(b))
                .expect("one worker at least");
            *free += cost;
        }
        Duration::from_secs_f64(lanes.iter().copied().fold(0.0, f64::max))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(t0: Instant, s: f64) -> Instant {
        t0 + Duration::from_secs_f64(s)
    }

    #[test]
    fn jobs_that_take_twice_their_estimate_double_the_rest_of_their_kind() {
        let mut eta = Eta::new(1);
        let t0 = eta.begun;
        for i in 0..4 {
            eta.add(i, "train".into(), 10.0);
        }
        eta.add(4, "classical".into(), 5.0);
        // Before anything finished: the estimates as they are, one after the other.
        assert_eq!(eta.remaining_at(t0).as_secs_f64().round(), 45.0);
        eta.start_at(0, t0);
        eta.finish_at(0, at(t0, 20.0));
        // Three trainings at 20 s each, and the classical job at the overall ratio (2).
        assert_eq!(eta.remaining_at(at(t0, 20.0)).as_secs_f64().round(), 70.0);
        // A running job counts what is left of it.
        eta.start_at(1, at(t0, 20.0));
        assert_eq!(eta.remaining_at(at(t0, 25.0)).as_secs_f64().round(), 65.0);
    }

    #[test]
    fn two_workers_share_the_rest_and_the_longest_lane_decides() {
        let mut eta = Eta::new(2);
        let t0 = eta.begun;
        eta.add(0, "a".into(), 30.0);
        eta.add(1, "b".into(), 10.0);
        eta.add(2, "b".into(), 10.0);
        // Lanes: 30 | 10 + 10.
        assert_eq!(eta.remaining_at(t0).as_secs_f64().round(), 30.0);
        eta.start_at(0, t0);
        eta.start_at(1, t0);
        eta.finish_at(1, at(t0, 5.0));
        // b ran at half its estimate, so job 2 takes 5 s; a has finished nothing and takes the
        // ratio over all kinds (0.5): 15 s, of which 10 are left.
        assert_eq!(eta.remaining_at(at(t0, 5.0)).as_secs_f64().round(), 10.0);
    }
}
