//! `ecm-remodel sweep` under `mpirun` (the `mpi` feature): rank 0 reads the spec, holds the queue of
//! points and `sweep.csv`, and solves points on its own `--jobs` threads; every other rank
//! asks rank 0 for a point, solves it (single-threaded), and sends back its row with the next
//! request. Points go to whichever rank asks first (dynamic load balancing), so a slow point
//! holds up one rank only. Waiting is by polling with short sleeps, not by MPI's busy-waiting
//! receive, so that an idle rank leaves its core to the others.

use std::collections::VecDeque;
use std::sync::Mutex;
use std::time::Duration;

use fem::Parallelism;
use mpi::collective::SystemOperation;
use mpi::point_to_point::MatchedReceiveVec;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;
use scenarios::sweep::Point;
use serde::{Deserialize, Serialize};

use super::context::Context;
use super::row::Row;
use super::runner::{Runner, drive, local_workers};
use super::store::Store;
use super::{SweepArgs, launched_ranks, spec_text};
use crate::input::input_error;

const TAG_REQUEST: i32 = 11;
const TAG_ASSIGN: i32 = 12;
const POLL: Duration = Duration::from_millis(5);

/// A worker's request for a point, carrying the row of the one it finished.
#[derive(Serialize, Deserialize)]
struct Request {
    row: Option<Row>,
}

#[derive(Serialize, Deserialize)]
enum Assign {
    Point(Vec<toml::Value>),
    Done,
}

/// Runs the sweep over the MPI ranks when started under `mpirun` with more than one; `None`
/// otherwise (the sweep then runs in this process alone).
pub fn run_if_launched(a: &SweepArgs) -> Option<anyhow::Result<()>> {
    // PMIx launchers (srun) may set no size: MPI itself is then asked.
    if launched_ranks() < 2 && std::env::var_os("PMIX_RANK").is_none() {
        return None;
    }
    // Rank 0's solver threads call no MPI: only its main thread does.
    let (universe, _) = mpi::initialize_with_threading(mpi::Threading::Funneled)?;
    let world = universe.world();
    if world.size() < 2 {
        return None;
    }
    Some(run_ranks(a, &world))
}

/// Whether every rank says yes.
fn all(world: &SimpleCommunicator, ok: bool) -> bool {
    let mut all_ok = 0i32;
    world.all_reduce_into(&i32::from(ok), &mut all_ok, SystemOperation::min());
    all_ok == 1
}

fn run_ranks(a: &SweepArgs, world: &SimpleCommunicator) -> anyhow::Result<()> {
    let rank = world.rank();
    // Every rank reads the spec (on a cluster the file system is shared); all go on only if
    // all could, so a bad spec stops every rank before rank 0 writes anything.
    let ctx = Context::load(a);
    if !all(world, ctx.is_ok()) {
        return match ctx {
            Err(e) => Err(e),
            Ok(_) if rank == 0 => Err(input_error(
                "another MPI rank could not read the sweep spec or its base scenario",
            )),
            Ok(_) => std::process::exit(2),
        };
    }
    let ctx = ctx?;
    // Then rank 0 opens the output; if it cannot, the others stop too.
    let store = (rank == 0).then(|| spec_text(a).and_then(|t| Store::open(&ctx, &t, a.quiet)));
    let opened = all(world, store.as_ref().is_none_or(|s| s.is_ok()));
    match store {
        Some(store) => {
            let store = store?;
            debug_assert!(opened);
            if !a.quiet {
                eprintln!(
                    "MPI: {} ranks, rank 0 solving on {} thread(s) beside the dispatch",
                    world.size(),
                    a.jobs.unwrap_or(1)
                );
            }
            let mut runner = Dispatcher {
                world,
                jobs: a.jobs.unwrap_or(1),
                idle: VecDeque::new(),
            };
            if let Err(e) = drive(a, &ctx, store, &mut runner) {
                // The other ranks wait for points that will not come: end them with this one.
                eprintln!("error: {e:#}");
                let code = if e.downcast_ref::<crate::input::InputError>().is_some() {
                    2
                } else {
                    1
                };
                world.abort(code);
            }
            Ok(())
        }
        None if !opened => std::process::exit(2),
        None => work(world, &ctx),
    }
}

/// Rank 0: serves points to the other ranks from the queue its own threads also take from.
struct Dispatcher<'a> {
    world: &'a SimpleCommunicator,
    jobs: usize,
    /// Ranks that asked for a point when there was none (waiting for the next batch).
    idle: VecDeque<i32>,
}

fn send(world: &SimpleCommunicator, to: i32, a: &Assign) {
    let bytes = serde_json::to_vec(a).expect("an assignment serialises");
    world
        .process_at_rank(to)
        .send_with_tag(&bytes[..], TAG_ASSIGN);
}

impl Dispatcher<'_> {
    /// Answers the requests waiting: each row returned is collected, each asker gets the next
    /// point or waits in `idle`. Returns the rows and the change in the number of points out
    /// on other ranks (handed out minus returned).
    fn serve(&mut self, queue: &Mutex<VecDeque<Point>>) -> anyhow::Result<(Vec<Row>, isize)> {
        let mut rows = Vec::new();
        let mut handed = 0isize;
        while let Some(probed) = self
            .world
            .any_process()
            .immediate_matched_probe_with_tag(TAG_REQUEST)
        {
            let (bytes, status) = probed.matched_receive_vec::<u8>();
            let req: Request = serde_json::from_slice(&bytes)
                .map_err(|e| anyhow::anyhow!("a malformed request from an MPI rank: {e}"))?;
            if let Some(r) = req.row {
                rows.push(r);
                handed -= 1;
            }
            self.idle.push_back(status.source_rank());
        }
        while !self.idle.is_empty() {
            let Some(p) = queue.lock().expect("queue").pop_front() else {
                break;
            };
            let to = self.idle.pop_front().expect("not empty");
            send(self.world, to, &Assign::Point(p.0));
            handed += 1;
        }
        Ok((rows, handed))
    }
}

impl Runner for Dispatcher<'_> {
    fn run(
        &mut self,
        ctx: &Context,
        points: Vec<Point>,
        done: &mut dyn FnMut(Row) -> anyhow::Result<()>,
    ) -> anyhow::Result<()> {
        let queue = Mutex::new(points.into_iter().collect::<VecDeque<_>>());
        let mut remote = 0isize;
        let jobs = self.jobs;
        // Hand out the first points before the local threads take theirs.
        let (rows, handed) = self.serve(&queue)?;
        remote += handed;
        for r in rows {
            // A row from the batch before (none is expected: that batch ended with all in).
            remote += 1;
            done(r)?;
        }
        let mut poll = || -> Option<anyhow::Result<Vec<Row>>> {
            match self.serve(&queue) {
                Ok((rows, handed)) => {
                    remote += handed;
                    if rows.is_empty() && remote == 0 && queue.lock().expect("queue").is_empty() {
                        None
                    } else {
                        Some(Ok(rows))
                    }
                }
                Err(e) => Some(Err(e)),
            }
        };
        local_workers(ctx, &queue, jobs, Parallelism::Serial, &mut poll, done)
    }

    fn workers(&self) -> usize {
        self.jobs + self.world.size() as usize - 1
    }

    fn close(&mut self) -> anyhow::Result<()> {
        let mut told = 0;
        let others = self.world.size() as usize - 1;
        let empty = Mutex::new(VecDeque::new());
        while told < others {
            let (rows, _) = self.serve(&empty)?;
            if !rows.is_empty() {
                anyhow::bail!("an MPI rank returned a row after the last batch");
            }
            while let Some(to) = self.idle.pop_front() {
                send(self.world, to, &Assign::Done);
                told += 1;
            }
            std::thread::sleep(POLL);
        }
        Ok(())
    }
}

/// A rank other than 0: asks for points and solves them until told there are no more.
fn work(world: &SimpleCommunicator, ctx: &Context) -> anyhow::Result<()> {
    let root = world.process_at_rank(0);
    let mut last: Option<Row> = None;
    loop {
        let req = serde_json::to_vec(&Request { row: last.take() })?;
        root.send_with_tag(&req[..], TAG_REQUEST);
        let msg = loop {
            if let Some(probed) = root.immediate_matched_probe_with_tag(TAG_ASSIGN) {
                break probed;
            }
            std::thread::sleep(POLL);
        };
        let (bytes, _) = msg.matched_receive_vec::<u8>();
        match serde_json::from_slice(&bytes)? {
            Assign::Point(v) => last = Some(ctx.run_point(&Point(v), Parallelism::Serial)),
            Assign::Done => return Ok(()),
        }
    }
}
