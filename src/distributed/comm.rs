//! The few collective operations the distributed mode needs, over byte buffers (rsmpi over the
//! system MPI), and the agreement on errors that makes a failure on one rank fail every rank.

use crate::error::{Error, Result};
use mpi::datatype::{Partition, PartitionMut};
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;

/// True when this process was started by an MPI launcher (`mpirun`, `mpiexec`, `srun`): the
/// launchers of Open MPI, MPICH (Hydra) and PMIx set these variables.
pub fn launched_by_mpi() -> bool {
    ["OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"]
        .iter()
        .any(|v| std::env::var_os(v).is_some())
}

/// The world communicator: this process's rank and the number of ranks.
pub struct Comm {
    world: SimpleCommunicator,
    pub rank: usize,
    pub size: usize,
    /// The message of the first failed agreement: a later step failing with that error passes
    /// it on unchanged instead of naming the rank again.
    failed: std::cell::RefCell<Option<String>>,
}

/// `data` with one trailing byte: an empty Rust buffer's address is 1 for bytes, which MPI
/// reads as `MPI_IN_PLACE`, so no buffer handed to MPI is ever empty (`split` drops the byte).
fn padded(data: &[u8]) -> Vec<u8> {
    let mut v = Vec::with_capacity(data.len() + 1);
    v.extend_from_slice(data);
    v.push(0);
    v
}

/// MPI counts and displacements are 32-bit: a message over 2^31 - 1 bytes is refused.
fn count(n: usize) -> Result<i32> {
    i32::try_from(n).map_err(|_| {
        Error::Input(format!(
            "a distributed message of {n} bytes exceeds MPI's 2^31 - 1 byte count; use more ranks"
        ))
    })
}

fn displacements(counts: &[i32]) -> Result<Vec<i32>> {
    let mut at = 0i64;
    let mut d = Vec::with_capacity(counts.len());
    for &c in counts {
        d.push(count(at as usize)?);
        at += c as i64;
    }
    count(at as usize)?;
    Ok(d)
}

impl Comm {
    /// The world of an initialised MPI universe.
    pub fn new(world: SimpleCommunicator) -> Comm {
        let (rank, size) = (world.rank() as usize, world.size() as usize);
        Comm {
            world,
            rank,
            size,
            failed: std::cell::RefCell::new(None),
        }
    }

    /// Every rank's buffer, on every rank, in rank order.
    pub fn all_gather(&self, data: &[u8]) -> Result<Vec<Vec<u8>>> {
        let data = &padded(data)[..];
        let mine = count(data.len())?;
        let mut counts = vec![0i32; self.size];
        self.world.all_gather_into(&mine, &mut counts[..]);
        let displs = displacements(&counts)?;
        let total: usize = counts.iter().map(|&c| c as usize).sum();
        let mut buf = vec![0u8; total];
        {
            let mut part = PartitionMut::new(&mut buf[..], &counts[..], &displs[..]);
            self.world.all_gather_varcount_into(data, &mut part);
        }
        Ok(split(&buf, &counts))
    }

    /// Every rank's buffer on rank 0, in rank order (`None` on the other ranks).
    pub fn gather(&self, data: &[u8]) -> Result<Option<Vec<Vec<u8>>>> {
        let data = &padded(data)[..];
        let root = self.world.process_at_rank(0);
        let mine = count(data.len())?;
        if self.rank == 0 {
            let mut counts = vec![0i32; self.size];
            root.gather_into_root(&mine, &mut counts[..]);
            let displs = displacements(&counts)?;
            let total: usize = counts.iter().map(|&c| c as usize).sum();
            let mut buf = vec![0u8; total];
            {
                let mut part = PartitionMut::new(&mut buf[..], &counts[..], &displs[..]);
                root.gather_varcount_into_root(data, &mut part);
            }
            Ok(Some(split(&buf, &counts)))
        } else {
            root.gather_into(&mine);
            root.gather_varcount_into(data);
            Ok(None)
        }
    }

    /// Personalised exchange: `out[r]` goes to rank r; returns what every rank sent here.
    pub fn all_to_all(&self, out: &[Vec<u8>]) -> Result<Vec<Vec<u8>>> {
        let out: Vec<Vec<u8>> = out.iter().map(|b| padded(b)).collect();
        let send_counts: Vec<i32> = out.iter().map(|b| count(b.len())).collect::<Result<_>>()?;
        let mut recv_counts = vec![0i32; self.size];
        self.world
            .all_to_all_into(&send_counts[..], &mut recv_counts[..]);
        let send: Vec<u8> = out.concat();
        let sd = displacements(&send_counts)?;
        let rd = displacements(&recv_counts)?;
        let total: usize = recv_counts.iter().map(|&c| c as usize).sum();
        let mut buf = vec![0u8; total];
        {
            let sp = Partition::new(&send[..], &send_counts[..], &sd[..]);
            let mut rp = PartitionMut::new(&mut buf[..], &recv_counts[..], &rd[..]);
            self.world.all_to_all_varcount_into(&sp, &mut rp);
        }
        Ok(split(&buf, &recv_counts))
    }

    /// Element-wise sum of `v` over every rank, on every rank (every rank passes the same
    /// length; integers, so exact in any order).
    pub fn sum_u64(&self, v: &mut [u64]) -> Result<()> {
        if v.is_empty() {
            return Ok(());
        }
        count(v.len())?;
        let send = v.to_vec();
        self.world
            .all_reduce_into(&send[..], v, mpi::collective::SystemOperation::sum());
        Ok(())
    }

    /// Collective agreement on a step's outcome: every rank passes its own result; if any
    /// rank failed, every rank returns an error carrying the message of the lowest failing
    /// rank (each rank then exits non-zero), otherwise its own value.
    pub fn agree<T, E: std::fmt::Display>(&self, r: std::result::Result<T, E>) -> Result<T> {
        // '!': this rank's own failure; '=': the error of an earlier failed agreement
        let msg = match &r {
            Ok(_) => Vec::new(),
            Err(e) => {
                let mut m = format!("{e:#}").into_bytes();
                m.insert(
                    0,
                    if self.failed.borrow().is_some() {
                        b'='
                    } else {
                        b'!'
                    },
                );
                m
            }
        };
        let all = self.all_gather(&msg)?;
        match all.iter().position(|m| !m.is_empty()) {
            None => r.map_err(|_| Error::Internal("agreement lost an error".into())),
            Some(k) => {
                let mut first = self.failed.borrow_mut();
                let text = match (all[k][0], first.as_ref()) {
                    (b'=', Some(t)) => t.clone(),
                    _ => format!(
                        "rank {k} of {} failed: {}",
                        self.size,
                        String::from_utf8_lossy(&all[k][1..])
                    ),
                };
                *first = Some(text.clone());
                Err(Error::Input(text))
            }
        }
    }
}

fn split(buf: &[u8], counts: &[i32]) -> Vec<Vec<u8>> {
    let mut at = 0usize;
    counts
        .iter()
        .map(|&c| {
            // every part carries the trailing byte of `padded`
            let v = buf[at..at + c as usize - 1].to_vec();
            at += c as usize;
            v
        })
        .collect()
}
