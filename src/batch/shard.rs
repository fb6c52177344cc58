//! Shards: one batch split across N processes (a Slurm job array, a Kubernetes Indexed Job, or any
//! N runs given `--shard K/N`), each rendering its share with no coordination.
//!
//! Job `i` (its index in the whole batch) belongs to shard `i % N`. Round-robin rather than
//! contiguous blocks because a sweep's cost per frame usually changes smoothly (the camera turns
//! towards a heavy mesh, a light sweeps in): blocks would hand one shard all the expensive frames,
//! while every N-th job gives each shard a sample of the whole range, and the shards' sizes differ by
//! at most one job. It is also stable: appending inputs to a batch moves no existing job to another
//! shard.
//!
//! Every shard reads the whole batch's inputs the same way (sorted globs, inputs in order), so the
//! shards agree on the indices without talking to each other; a shard then makes only its own
//! jobs ([`super::Batch::shard_jobs`]), so its planning takes time in its share and the number of
//! inputs, not in the whole batch's frames.

use std::fmt;
use std::str::FromStr;

use super::job::Job;
use crate::{Error, Result};

/// Shard `index` of `count` (0-based: `0 <= index < count`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Shard {
    /// This shard, 0-based.
    pub index: usize,
    /// Number of shards, at least 1.
    pub count: usize,
}

impl Shard {
    /// The whole batch: one shard.
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// Shard `index` of `count`; `what` names where the numbers came from, in the error.
    fn checked(index: usize, count: usize, what: &str) -> Result<Shard> {
        if count == 0 {
            return Err(batch_err(
                what,
                "the number of shards must be at least 1".into(),
            ));
        }
        if index >= count {
            return Err(batch_err(
                what,
                format!(
                    "shard {index} of {count} does not exist: shards are numbered 0 to {}",
                    count - 1
                ),
            ));
        }
        Ok(Shard { index, count })
    }

    /// Parses `--shard K/N`: K is 0-based, `0 <= K < N`.
    pub fn parse(text: &str) -> Result<Shard> {
        let bad = || {
            batch_err(
                "--shard",
                format!(
                    "`{text}` is not K/N with 0 <= K < N (for example 0/8, the first of 8 shards)"
                ),
            )
        };
        let (k, n) = text.split_once('/').ok_or_else(bad)?;
        let k: usize = k.parse().map_err(|_| bad())?;
        let n: usize = n.parse().map_err(|_| bad())?;
        Shard::checked(k, n, "--shard")
    }

    /// This process's shard, from `--shard` (`explicit`), or else from the environment of a Slurm
    /// array task or a Kubernetes Indexed Job; the whole batch when none applies. See
    /// [`Shard::resolve`].
    pub fn from_env(explicit: Option<Shard>, count_flag: Option<usize>) -> Result<Shard> {
        Shard::resolve(explicit, count_flag, |name| std::env::var(name).ok())
    }

    /// [`Shard::from_env`] with the environment given as a lookup (an empty value counts as unset):
    ///
    /// 1. `explicit` (`--shard K/N`) wins.
    /// 2. `SLURM_ARRAY_TASK_ID` with `SLURM_ARRAY_TASK_COUNT`: K is `(ID - MIN) / STEP` with
    ///    `SLURM_ARRAY_TASK_MIN` (default 0) and `SLURM_ARRAY_TASK_STEP` (default 1), so
    ///    `--array=0-7`, `--array=1-8` and `--array=0-14:2` all give shards 0 to 7 of 8.
    /// 3. `JOB_COMPLETION_INDEX` (Kubernetes Indexed Jobs), with N from `count_flag`
    ///    (`--shard-count`) or else `ILLUM_SHARD_COUNT`, since the pod is not told its Job's
    ///    completions.
    /// 4. The whole batch.
    ///
    /// A `count_flag` that contradicts the count found in 1 or 2 is an error, not a silent choice:
    /// disagreeing shards would skip or repeat jobs.
    pub fn resolve(
        explicit: Option<Shard>,
        count_flag: Option<usize>,
        env: impl Fn(&str) -> Option<String>,
    ) -> Result<Shard> {
        let var = |name: &str| env(name).filter(|v| !v.trim().is_empty());
        let number = |name: &str| -> Result<Option<usize>> {
            var(name)
                .map(|v| {
                    v.trim().parse::<usize>().map_err(|_| {
                        batch_err(name, format!("`{v}` is not a non-negative integer"))
                    })
                })
                .transpose()
        };
        let agree = |shard: Shard, from: &str| match count_flag {
            Some(n) if n != shard.count => Err(batch_err(
                "--shard-count",
                format!("{n} contradicts {from}, which gives {} shards", shard.count),
            )),
            _ => Ok(shard),
        };

        if let Some(shard) = explicit {
            let shard = Shard::checked(shard.index, shard.count, "--shard")?;
            return agree(shard, "--shard");
        }
        if let Some(id) = number("SLURM_ARRAY_TASK_ID")? {
            return agree(slurm_shard(id, &number)?, "SLURM_ARRAY_TASK_COUNT");
        }
        if let Some(index) = number("JOB_COMPLETION_INDEX")? {
            let count = match count_flag {
                Some(n) => Some((n, "--shard-count")),
                None => number("ILLUM_SHARD_COUNT")?.map(|n| (n, "ILLUM_SHARD_COUNT")),
            };
            let (count, from) = count.ok_or_else(|| {
                batch_err(
                    "JOB_COMPLETION_INDEX",
                    "is set but neither --shard-count nor ILLUM_SHARD_COUNT gives the number of \
                     shards (the Job's completions)"
                        .into(),
                )
            })?;
            return Shard::checked(index, count, &format!("JOB_COMPLETION_INDEX with {from}"));
        }
        Ok(Shard::WHOLE)
    }

    /// Whether the job at `index` in the whole batch is this shard's.
    pub fn contains(&self, index: usize) -> bool {
        self.count > 0 && index % self.count == self.index
    }

    /// How many of a batch of `total` jobs are this shard's.
    pub fn share(&self, total: usize) -> usize {
        if self.count == 0 || self.index >= total {
            0
        } else {
            (total - self.index - 1) / self.count + 1
        }
    }

    /// The batch indices of this shard's jobs in a batch of `total`, in order.
    pub fn indices(&self, total: usize) -> impl Iterator<Item = usize> {
        let (start, step) = if self.count == 0 {
            (total, 1)
        } else {
            (self.index, self.count)
        };
        (start..total).step_by(step)
    }

    /// This shard's jobs, in batch order. Membership is by [`Job::index`], not by position in
    /// `jobs`, so a list already filtered (say, by `--resume`) selects the same jobs.
    pub fn select(&self, jobs: Vec<Job>) -> Vec<Job> {
        jobs.into_iter()
            .filter(|j| self.contains(j.index))
            .collect()
    }
}

impl Default for Shard {
    fn default() -> Self {
        Shard::WHOLE
    }
}

impl FromStr for Shard {
    type Err = Error;
    fn from_str(text: &str) -> Result<Shard> {
        Shard::parse(text)
    }
}

/// `K/N`, as `--shard` takes it.
impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// The shard of Slurm array task `id`, given the lookup of the other `SLURM_ARRAY_TASK_*` numbers.
/// Only evenly spaced arrays (`MIN`, `MIN + STEP`, ..., `MAX`) can be numbered from their IDs; a
/// list such as `--array=1,2,9` is refused in every task, rather than rendering some shards twice
/// and others never.
fn slurm_shard(id: usize, number: &dyn Fn(&str) -> Result<Option<usize>>) -> Result<Shard> {
    let err = |message: String| batch_err("SLURM_ARRAY_TASK_ID", message);
    let count = number("SLURM_ARRAY_TASK_COUNT")?
        .ok_or_else(|| err("is set but SLURM_ARRAY_TASK_COUNT is not".into()))?;
    let min = number("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
    let step = number("SLURM_ARRAY_TASK_STEP")?.unwrap_or(1);
    let max = number("SLURM_ARRAY_TASK_MAX")?;
    let offset = id
        .checked_sub(min)
        .ok_or_else(|| err(format!("{id} is below SLURM_ARRAY_TASK_MIN {min}")))?;
    let spanned = count
        .checked_sub(1)
        .and_then(|n| n.checked_mul(step))
        .and_then(|n| n.checked_add(min));
    let even = step > 0 && offset % step == 0 && max.is_none_or(|max| Some(max) == spanned);
    if !even {
        let max = max.map_or("unset".to_string(), |m| m.to_string());
        return Err(err(format!(
            "task {id} of an array that is not evenly spaced (SLURM_ARRAY_TASK_MIN {min}, MAX {max}, \
             STEP {step}, COUNT {count}): use a range such as --array=0-{}",
            count.saturating_sub(1)
        )));
    }
    let index = offset / step;
    Shard::checked(index, count, "SLURM_ARRAY_TASK_ID").map_err(|_| {
        err(format!(
            "task {id} is shard {index} ((ID - MIN) / STEP), which is not below \
             SLURM_ARRAY_TASK_COUNT {count}"
        ))
    })
}

fn batch_err(what: &str, message: String) -> Error {
    Error::Batch {
        what: what.to_string(),
        message,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;
    use std::path::PathBuf;

    fn jobs(n: usize) -> Vec<Job> {
        (0..n)
            .map(|i| Job {
                index: i,
                input: PathBuf::from("s.toml"),
                frame: Some(i),
                output: PathBuf::from(format!("o/s_{i:05}.png")),
            })
            .collect()
    }

    #[test]
    fn parse_takes_zero_based_k_of_n() {
        assert_eq!(Shard::parse("0/1").unwrap(), Shard::WHOLE);
        assert_eq!(Shard::parse("3/8").unwrap(), Shard { index: 3, count: 8 });
        assert_eq!("7/8".parse::<Shard>().unwrap().to_string(), "7/8");
        for bad in ["", "3", "3/", "/8", "a/8", "-1/8", "1/2/3", "1.5/4", " 1/4"] {
            let err = Shard::parse(bad).unwrap_err().to_string();
            assert_eq!(
                err,
                format!("--shard: `{bad}` is not K/N with 0 <= K < N (for example 0/8, the first of 8 shards)")
            );
        }
        assert_eq!(
            Shard::parse("8/8").unwrap_err().to_string(),
            "--shard: shard 8 of 8 does not exist: shards are numbered 0 to 7"
        );
        assert_eq!(
            Shard::parse("0/0").unwrap_err().to_string(),
            "--shard: the number of shards must be at least 1"
        );
    }

    #[test]
    fn shards_are_disjoint_and_cover_the_batch() {
        for count in 1..=7 {
            for len in [0, 1, 2, 5, 6, 7, 8, 13, 49, 100, 1001] {
                let shards: Vec<Vec<Job>> = (0..count)
                    .map(|index| Shard { index, count }.select(jobs(len)))
                    .collect();
                let mut owner: HashMap<usize, usize> = HashMap::new();
                for (k, mine) in shards.iter().enumerate() {
                    for job in mine {
                        let before = owner.insert(job.index, k);
                        assert_eq!(
                            before, None,
                            "job {} in shards {before:?} and {k}",
                            job.index
                        );
                    }
                    // Batch order within a shard, and balanced to within one job.
                    assert!(mine.windows(2).all(|w| w[0].index < w[1].index));
                    assert!(mine.len() == len / count || mine.len() == len / count + 1);
                }
                assert_eq!(owner.len(), len, "{count} shards of {len} jobs miss some");
                let again: Vec<Vec<Job>> = (0..count)
                    .map(|index| Shard { index, count }.select(jobs(len)))
                    .collect();
                assert_eq!(shards, again, "not deterministic");
            }
        }
    }

    #[test]
    fn membership_follows_the_batch_index_not_the_position() {
        let remaining: Vec<Job> = jobs(10).into_iter().filter(|j| j.index >= 4).collect();
        let picked: Vec<usize> = Shard { index: 1, count: 3 }
            .select(remaining)
            .iter()
            .map(|j| j.index)
            .collect();
        assert_eq!(picked, [4, 7]);
        // A hand-built shard with no shards selects nothing rather than dividing by zero.
        assert!(!Shard { index: 0, count: 0 }.contains(0));
    }

    fn resolve(explicit: Option<&str>, flag: Option<usize>, env: &[(&str, &str)]) -> Result<Shard> {
        let env: HashMap<String, String> = env
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        let explicit = explicit.map(|s| Shard::parse(s).unwrap());
        Shard::resolve(explicit, flag, |name| env.get(name).cloned())
    }

    fn shard(index: usize, count: usize) -> Shard {
        Shard { index, count }
    }

    #[test]
    fn the_environment_gives_the_shard() {
        let slurm = [
            ("SLURM_ARRAY_TASK_ID", "3"),
            ("SLURM_ARRAY_TASK_COUNT", "8"),
        ];
        let k8s = [("JOB_COMPLETION_INDEX", "5"), ("ILLUM_SHARD_COUNT", "8")];
        assert_eq!(resolve(None, None, &[]).unwrap(), Shard::WHOLE);
        assert_eq!(resolve(None, None, &slurm).unwrap(), shard(3, 8));
        assert_eq!(resolve(Some("1/2"), None, &slurm).unwrap(), shard(1, 2));
        assert_eq!(resolve(Some("1/2"), Some(2), &k8s).unwrap(), shard(1, 2));
        assert_eq!(resolve(None, Some(8), &slurm).unwrap(), shard(3, 8));
        let from_one = [
            ("SLURM_ARRAY_TASK_ID", "8"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_COUNT", "8"),
        ];
        assert_eq!(resolve(None, None, &from_one).unwrap(), shard(7, 8));
        // --array=4-18:2 is 8 tasks: 4, 6, ..., 18.
        let stepped = |id: &'static str| {
            let env = [
                ("SLURM_ARRAY_TASK_ID", id),
                ("SLURM_ARRAY_TASK_MIN", "4"),
                ("SLURM_ARRAY_TASK_MAX", "18"),
                ("SLURM_ARRAY_TASK_STEP", "2"),
                ("SLURM_ARRAY_TASK_COUNT", "8"),
            ];
            resolve(None, None, &env).unwrap()
        };
        assert_eq!(
            (stepped("4"), stepped("10"), stepped("18")),
            (shard(0, 8), shard(3, 8), shard(7, 8))
        );
        assert_eq!(resolve(None, None, &k8s).unwrap(), shard(5, 8));
        assert_eq!(
            resolve(None, Some(6), &k8s).unwrap(),
            shard(5, 6),
            "the flag beats the variable"
        );
        let index_only = [("JOB_COMPLETION_INDEX", "2")];
        assert_eq!(resolve(None, Some(4), &index_only).unwrap(), shard(2, 4));
        let blank = [("SLURM_ARRAY_TASK_ID", ""), ("JOB_COMPLETION_INDEX", " ")];
        assert_eq!(
            resolve(None, None, &blank).unwrap(),
            Shard::WHOLE,
            "empty values are unset"
        );
        let both = [slurm[0], slurm[1], k8s[0], k8s[1]];
        assert_eq!(
            resolve(None, None, &both).unwrap(),
            shard(3, 8),
            "Slurm comes first"
        );
    }

    #[test]
    fn bad_environments_are_clear_errors() {
        type Env<'a> = &'a [(&'a str, &'a str)];
        let cases: [(Option<usize>, Env, &str); 11] = [
            (None, &[("SLURM_ARRAY_TASK_ID", "3")], "SLURM_ARRAY_TASK_ID: is set but SLURM_ARRAY_TASK_COUNT is not"),
            (None, &[("SLURM_ARRAY_TASK_ID", "x"), ("SLURM_ARRAY_TASK_COUNT", "8")], "SLURM_ARRAY_TASK_ID: `x` is not a non-negative integer"),
            (None, &[("SLURM_ARRAY_TASK_ID", "0"), ("SLURM_ARRAY_TASK_MIN", "1"), ("SLURM_ARRAY_TASK_COUNT", "8")], "SLURM_ARRAY_TASK_ID: 0 is below SLURM_ARRAY_TASK_MIN 1"),
            (None, &[("SLURM_ARRAY_TASK_ID", "14"), ("SLURM_ARRAY_TASK_COUNT", "8")], "SLURM_ARRAY_TASK_ID: task 14 is shard 14 ((ID - MIN) / STEP), which is not below SLURM_ARRAY_TASK_COUNT 8"),
            (None, &[("SLURM_ARRAY_TASK_ID", "2"), ("SLURM_ARRAY_TASK_COUNT", "3"), ("SLURM_ARRAY_TASK_MIN", "1"), ("SLURM_ARRAY_TASK_MAX", "9"), ("SLURM_ARRAY_TASK_STEP", "1")], "SLURM_ARRAY_TASK_ID: task 2 of an array that is not evenly spaced (SLURM_ARRAY_TASK_MIN 1, MAX 9, STEP 1, COUNT 3): use a range such as --array=0-2"),
            (None, &[("SLURM_ARRAY_TASK_ID", "3"), ("SLURM_ARRAY_TASK_COUNT", "8"), ("SLURM_ARRAY_TASK_STEP", "2")], "SLURM_ARRAY_TASK_ID: task 3 of an array that is not evenly spaced (SLURM_ARRAY_TASK_MIN 0, MAX unset, STEP 2, COUNT 8): use a range such as --array=0-7"),
            (None, &[("SLURM_ARRAY_TASK_ID", "3"), ("SLURM_ARRAY_TASK_COUNT", "8"), ("SLURM_ARRAY_TASK_STEP", "0")], "SLURM_ARRAY_TASK_ID: task 3 of an array that is not evenly spaced (SLURM_ARRAY_TASK_MIN 0, MAX unset, STEP 0, COUNT 8): use a range such as --array=0-7"),
            (Some(4), &[("SLURM_ARRAY_TASK_ID", "1"), ("SLURM_ARRAY_TASK_COUNT", "8")], "--shard-count: 4 contradicts SLURM_ARRAY_TASK_COUNT, which gives 8 shards"),
            (None, &[("JOB_COMPLETION_INDEX", "2")], "JOB_COMPLETION_INDEX: is set but neither --shard-count nor ILLUM_SHARD_COUNT gives the number of shards (the Job's completions)"),
            (None, &[("JOB_COMPLETION_INDEX", "8"), ("ILLUM_SHARD_COUNT", "8")], "JOB_COMPLETION_INDEX with ILLUM_SHARD_COUNT: shard 8 of 8 does not exist: shards are numbered 0 to 7"),
            (Some(0), &[("JOB_COMPLETION_INDEX", "0")], "JOB_COMPLETION_INDEX with --shard-count: the number of shards must be at least 1"),
        ];
        for (flag, env, message) in cases {
            assert_eq!(resolve(None, flag, env).unwrap_err().to_string(), message);
        }
        let err = resolve(Some("1/2"), Some(3), &[]).unwrap_err().to_string();
        assert_eq!(
            err,
            "--shard-count: 3 contradicts --shard, which gives 2 shards"
        );
        let bad = Shard::resolve(Some(shard(2, 2)), None, |_| None)
            .unwrap_err()
            .to_string();
        assert_eq!(
            bad,
            "--shard: shard 2 of 2 does not exist: shards are numbered 0 to 1"
        );
    }
}
