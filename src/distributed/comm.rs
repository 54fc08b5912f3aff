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

    /// Every rank's message length, on every rank, checked against MPI's 32-bit counts: the
    /// same outcome on every rank (an oversized message on one rank fails them all, before
    /// any rank enters the data's collective).
    fn lengths(&self, n: usize) -> Result<(Vec<i32>, Vec<i32>)> {
        let mine = n as u64;
        let mut all = vec![0u64; self.size];
        self.world.all_gather_into(&mine, &mut all[..]);
        let counts = all
            .iter()
            .enumerate()
            .map(|(r, &c)| count(c as usize).map_err(|e| Error::Input(format!("rank {r}: {e}"))))
            .collect::<Result<Vec<i32>>>()?;
        let displs = displacements(&counts)?;
        Ok((counts, displs))
    }

    /// Every rank's buffer, on every rank, in rank order.
    pub fn all_gather(&self, data: &[u8]) -> Result<Vec<Vec<u8>>> {
        let data = &padded(data)[..];
        let (counts, displs) = self.lengths(data.len())?;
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
        let (counts, displs) = self.lengths(data.len())?;
        if self.rank == 0 {
            let total: usize = counts.iter().map(|&c| c as usize).sum();
            let mut buf = vec![0u8; total];
            {
                let mut part = PartitionMut::new(&mut buf[..], &counts[..], &displs[..]);
                root.gather_varcount_into_root(data, &mut part);
            }
            Ok(Some(split(&buf, &counts)))
        } else {
            root.gather_varcount_into(data);
            Ok(None)
        }
    }

    /// Personalised exchange: `out[r]` goes to rank r; returns what every rank sent here.
    pub fn all_to_all(&self, out: &[Vec<u8>]) -> Result<Vec<Vec<u8>>> {
        if out.len() != self.size {
            return Err(Error::Internal(format!(
                "all-to-all with {} buffers for {} ranks",
                out.len(),
                self.size
            )));
        }
        // every buffer padded (`padded`) directly into the send buffer, below
        let send64: Vec<u64> = out.iter().map(|b| b.len() as u64 + 1).collect();
        let mut recv64 = vec![0u64; self.size];
        self.world.all_to_all_into(&send64[..], &mut recv64[..]);
        // what this rank sends and receives must fit MPI's counts: agreed, so that an
        // oversized exchange on one rank fails every rank before the data moves
        let checked = (|| -> Result<_> {
            let sc: Vec<i32> = send64
                .iter()
                .map(|&c| count(c as usize))
                .collect::<Result<_>>()?;
            let rc: Vec<i32> = recv64
                .iter()
                .map(|&c| count(c as usize))
                .collect::<Result<_>>()?;
            let (sd, rd) = (displacements(&sc)?, displacements(&rc)?);
            Ok((sc, rc, sd, rd))
        })();
        let (send_counts, recv_counts, sd, rd) = self.agree(checked)?;
        let mut send: Vec<u8> = Vec::with_capacity(send64.iter().sum::<u64>() as usize);
        for b in out {
            send.extend_from_slice(b);
            send.push(0);
        }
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
        self.reduce_u64(v, mpi::collective::SystemOperation::sum())
    }

    /// Element-wise maximum of `v` over every rank, on every rank (as [`Comm::sum_u64`]).
    pub fn max_u64(&self, v: &mut [u64]) -> Result<()> {
        self.reduce_u64(v, mpi::collective::SystemOperation::max())
    }

    fn reduce_u64(&self, v: &mut [u64], op: mpi::collective::SystemOperation) -> Result<()> {
        // every rank must pass the same length: checked collectively first (the largest and
        // the smallest length), so a mismatch fails every rank instead of the reduction
        let mut range = [v.len() as u64, u64::MAX - v.len() as u64];
        let send = range;
        self.world.all_reduce_into(
            &send[..],
            &mut range[..],
            mpi::collective::SystemOperation::max(),
        );
        let (longest, shortest) = (range[0], u64::MAX - range[1]);
        if longest != shortest {
            return Err(Error::Internal(format!(
                "an element-wise sum over vectors of {shortest} to {longest} elements"
            )));
        }
        if v.is_empty() {
            return Ok(());
        }
        count(v.len())?;
        let send = v.to_vec();
        self.world.all_reduce_into(&send[..], v, op);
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
