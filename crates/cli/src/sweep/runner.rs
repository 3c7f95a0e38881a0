//! How the points of a batch get run (threads here, or MPI ranks: [`Runner`]), their
//! progress, and the batches of a sweep.

use std::collections::VecDeque;
use std::sync::Mutex;
use std::time::Instant;

use fem::Parallelism;
use scenarios::sweep::Point;

use crate::files;

use super::SweepArgs;
use super::context::Context;
use super::row::Row;
use super::store::Store;

/// Progress of a batch on stderr: each finished point, with an estimate of the time left.
pub struct Progress {
    start: Instant,
    total: usize,
    done: usize,
    busy_s: f64,
    workers: usize,
    quiet: bool,
    pub what: String,
}

impl Progress {
    pub fn new(total: usize, workers: usize, quiet: bool, what: String) -> Self {
        Self {
            start: Instant::now(),
            total,
            done: 0,
            busy_s: 0.0,
            workers,
            quiet,
            what,
        }
    }

    pub fn finished(&mut self, row: &Row, fields: &[String]) {
        self.done += 1;
        self.busy_s += row.wall_time_s;
        if self.quiet {
            return;
        }
        let result = match &row.measures {
            Some(m) => format!(
                "{}{}, d/r {}",
                if m.tether { "tether" } else { "no tether" },
                m.tether_width
                    .filter(|_| m.tether)
                    .map_or(String::new(), |w| format!(" (width {w:.3})")),
                m.deformed_distance_radii
                    .map_or("-".into(), |d| format!("{d:.2}"))
            ),
            None => format!("FAILED: {}", crate::input::excerpt(&row.error, 200)),
        };
        let left = self.total - self.done;
        let eta =
            self.busy_s / self.done as f64 * left as f64 / self.workers.min(left.max(1)) as f64;
        eprintln!(
            "[{:7.1}s] {} {:>4}/{}: {} -> {result} in {:.1} s; about {} left in this batch",
            self.start.elapsed().as_secs_f64(),
            self.what,
            self.done,
            self.total,
            scenarios::sweep::label(fields, &row.key),
            row.wall_time_s,
            duration(eta)
        );
    }
}

fn duration(s: f64) -> String {
    if s < 90.0 {
        format!("{s:.0} s")
    } else if s < 5400.0 {
        format!("{:.1} min", s / 60.0)
    } else {
        format!("{:.1} h", s / 3600.0)
    }
}

/// How the points of a batch get run: by threads here, or over MPI ranks too.
pub trait Runner {
    /// Runs `points`, giving each finished row to `done` as it comes.
    fn run(
        &mut self,
        ctx: &Context,
        points: Vec<Point>,
        done: &mut dyn FnMut(Row) -> anyhow::Result<()>,
    ) -> anyhow::Result<()>;
    /// Workers solving at once, for the estimate of the time left.
    fn workers(&self) -> usize;
    /// After the last batch: tells whoever waits for work that there is none.
    fn close(&mut self) -> anyhow::Result<()> {
        Ok(())
    }
}

/// `jobs` threads of this process taking points from one queue.
pub struct LocalRunner {
    pub jobs: usize,
}

pub fn default_jobs() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

impl Runner for LocalRunner {
    fn run(
        &mut self,
        ctx: &Context,
        points: Vec<Point>,
        done: &mut dyn FnMut(Row) -> anyhow::Result<()>,
    ) -> anyhow::Result<()> {
        let queue = Mutex::new(points.into_iter().collect::<VecDeque<_>>());
        let parallelism = if self.jobs == 1 {
            Parallelism::Rayon
        } else {
            Parallelism::Serial
        };
        local_workers(ctx, &queue, self.jobs, parallelism, &mut || None, done)
    }

    fn workers(&self) -> usize {
        self.jobs
    }
}

/// Runs `jobs` worker threads on `queue` until it is empty and they are done, handing rows to
/// `done` on this thread; `poll` is called about every 10 ms meanwhile, for work that comes from
/// elsewhere (MPI requests), and returns rows finished there.
pub fn local_workers(
    ctx: &Context,
    queue: &Mutex<VecDeque<Point>>,
    jobs: usize,
    parallelism: Parallelism,
    poll: &mut dyn FnMut() -> Option<anyhow::Result<Vec<Row>>>,
    done: &mut dyn FnMut(Row) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    let (tx, rx) = std::sync::mpsc::channel::<Row>();
    std::thread::scope(|scope| -> anyhow::Result<()> {
        for _ in 0..jobs {
            let tx = tx.clone();
            scope.spawn(move || {
                loop {
                    let next = queue.lock().expect("queue").pop_front();
                    let Some(p) = next else { break };
                    let row = match parallelism {
                        // On a thread of the pool, as a run's solve (run_cmd).
                        Parallelism::Rayon => rayon::scope(|_| ctx.run_point(&p, parallelism)),
                        Parallelism::Serial => ctx.run_point(&p, parallelism),
                    };
                    if tx.send(row).is_err() {
                        break;
                    }
                }
            });
        }
        drop(tx);
        // On an error (sweep.csv cannot be written, say) no new point starts: the workers
        // finish the ones they hold and the error is returned.
        let stop = |e: anyhow::Error| {
            queue.lock().expect("queue").clear();
            Err(e)
        };
        let result = (|| -> anyhow::Result<()> {
            loop {
                let local_over = match rx.recv_timeout(std::time::Duration::from_millis(10)) {
                    Ok(row) => {
                        done(row)?;
                        false
                    }
                    Err(std::sync::mpsc::RecvTimeoutError::Timeout) => false,
                    Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => true,
                };
                match poll() {
                    Some(rows) => {
                        for r in rows? {
                            done(r)?;
                        }
                    }
                    // Local work is over and none is out elsewhere.
                    None if local_over => return Ok(()),
                    None => {}
                }
                if local_over {
                    // Remote work in flight: wait for it without spinning.
                    std::thread::sleep(std::time::Duration::from_millis(10));
                }
            }
        })();
        result.or_else(stop)
    })
}

/// The batches of a sweep: its points, then each refinement round's midpoints; rows to the
/// store as they finish; the map, separatrix and summary at the end.
pub fn drive(
    a: &SweepArgs,
    ctx: &Context,
    mut store: Store,
    runner: &mut dyn Runner,
) -> anyhow::Result<()> {
    let start = Instant::now();
    let mut batch = ctx.spec.points.clone();
    let rounds = ctx.spec.refine.as_ref().map_or(0, |r| r.rounds);
    let mut ran = 0usize;
    let mut busy = 0.0f64;
    for round in 0..=rounds {
        if round > 0 {
            // A midpoint made before that failed stays failed: not made again.
            let made = store.made();
            batch = ctx.spec.bisect(&store.solved());
            batch.retain(|p| !made.contains(&p.key()));
            if batch.is_empty() {
                break;
            }
        }
        store.order.extend(batch.iter().cloned());
        let todo: Vec<Point> = batch
            .iter()
            .filter(|p| !store.rows.contains_key(&p.key()))
            .cloned()
            .collect();
        let what = if round == 0 {
            "point".to_string()
        } else {
            format!("refinement {round}/{rounds}, point")
        };
        if !a.quiet && todo.len() < batch.len() {
            eprintln!(
                "{}: {} of {} points already in sweep.csv",
                if round == 0 {
                    "grid".into()
                } else {
                    format!("refinement round {round}")
                },
                batch.len() - todo.len(),
                batch.len()
            );
        }
        let mut progress = Progress::new(todo.len(), runner.workers(), a.quiet, what);
        runner.run(ctx, todo, &mut |row| {
            progress.finished(&row, &ctx.spec.fields);
            ran += 1;
            busy += row.wall_time_s;
            store.add(row)
        })?;
    }
    runner.close()?;
    let rows = store.finish(&ctx.spec)?;
    let elapsed = start.elapsed().as_secs_f64();
    super::plot::finish(ctx, &rows, &store, a.quiet)?;
    let failed = rows.iter().filter(|r| r.measures.is_none()).count();
    if !a.quiet {
        let rate = if ran > 0 {
            format!(
                "; {ran} points run in {}: {:.2} points per minute, {:.1} s per point",
                duration(elapsed),
                60.0 * ran as f64 / elapsed,
                busy / ran as f64
            )
        } else {
            String::new()
        };
        eprintln!(
            "sweep {}: {} points, {failed} failed{rate}",
            ctx.spec.name,
            rows.len()
        );
    }
    println!("{}", ctx.out.join(files::SWEEP_CSV).display());
    if failed > 0 {
        eprintln!(
            "warning: {failed} points failed; their rows in sweep.csv say why (they are rerun when the sweep is started again only if their rows are deleted)"
        );
    }
    Ok(())
}
