#pragma once
// Shards of a study, for job arrays: `motopt run STUDY --shard i/N` solves the cases whose content
// hash falls in shard i of N (0-based), so N runs into N databases cover the study once, and a
// case stays in its shard whatever else the study holds (it grew, or another grid was added).
#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "study/study.hpp"

namespace motopt::study {

/// Most shards (N): as many as a study can have cases.
inline constexpr int kMaxShards = kMaxCases;

struct Shard {
  int index = 0;  // i, 0-based: 0 ≤ i < count
  int count = 1;  // N ≥ 1
};

/// An environment variable's value, nullopt when unset (std::getenv in motopt, a map in tests).
using Environment = std::function<std::optional<std::string>(const std::string& name)>;

/// The process's environment (std::getenv).
Environment process_environment();

/// `--shard` text: "i/N" (decimal, 0 ≤ i < N ≤ kMaxShards) or "auto" (shard_from_slurm). Throws
/// InputError starting with "--shard" for anything else.
Shard parse_shard(const std::string& text, const Environment& env);

/// The shard of a Slurm job-array task: i = (SLURM_ARRAY_TASK_ID − SLURM_ARRAY_TASK_MIN) /
/// SLURM_ARRAY_TASK_STEP (1 when unset), N = SLURM_ARRAY_TASK_COUNT, so `--array=0-3`,
/// `--array=1-4` and `--array=1-7:2` all give shards 0/4 … 3/4. Throws InputError naming the
/// variable when one is missing or not a number, or when the array's indices are not evenly
/// spaced from MIN to SLURM_ARRAY_TASK_MAX (`--array=0,5,7`: no task could know its shard).
Shard shard_from_slurm(const Environment& env);

/// The shard a case belongs to among `count`: the first 64 bits of its hash (16 hex digits, as an
/// unsigned big-endian number) mod count. Throws std::invalid_argument for a hash that does not
/// start with 16 hex digits or a count < 1.
int shard_of(const std::string& hash, int count);

/// The study with only the cases of the shard (their study indices kept), everything else equal.
Study select_shard(Study s, const Shard& shard);

/// "i/N".
std::string to_string(const Shard& shard);

}  // namespace motopt::study
