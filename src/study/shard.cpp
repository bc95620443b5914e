#include "study/shard.hpp"

#include <algorithm>
#include <charconv>
#include <cstdlib>
#include <stdexcept>
#include <system_error>

#include "model/errors.hpp"

namespace motopt::study {
namespace {

/// A whole decimal number without sign, spaces or leading '+' (nullopt otherwise, or past int64).
std::optional<int64_t> decimal(const std::string& s) {
  if (s.empty() || s.size() > 18) return std::nullopt;
  int64_t v = 0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (r.ec != std::errc() || r.ptr != s.data() + s.size() || v < 0) return std::nullopt;
  return v;
}

const char* const kUsage = "expected i/N with 0 ≤ i < N (0-based, e.g. 0/4 … 3/4), or auto";

}  // namespace

Environment process_environment() {
  return [](const std::string& name) -> std::optional<std::string> {
    const char* v = std::getenv(name.c_str());
    if (!v) return std::nullopt;
    return std::string(v);
  };
}

Shard parse_shard(const std::string& text, const Environment& env) {
  if (text == "auto") return shard_from_slurm(env);
  const auto slash = text.find('/');
  const std::string bad = "--shard: '" + text + "': ";
  if (slash == std::string::npos) throw InputError(bad + kUsage);
  const auto i = decimal(text.substr(0, slash)), n = decimal(text.substr(slash + 1));
  if (!i || !n) throw InputError(bad + kUsage);
  if (*n < 1 || *n > kMaxShards)
    throw InputError(bad + "N must be in [1, " + std::to_string(kMaxShards) + "]");
  if (*i >= *n) throw InputError(bad + "i must be in [0, N − 1] (shards are 0-based)");
  return {static_cast<int>(*i), static_cast<int>(*n)};
}

Shard shard_from_slurm(const Environment& env) {
  const std::string where = "--shard auto: ";
  auto number = [&](const std::string& name, bool required) -> std::optional<int64_t> {
    const std::optional<std::string> v = env(name);
    if (!v) {
      if (!required) return std::nullopt;
      throw InputError(where + name + " is not set (not a task of a Slurm job array, sbatch --array; give --shard i/N)");
    }
    const auto d = decimal(*v);
    if (!d) throw InputError(where + name + "='" + *v + "': not a whole number ≥ 0");
    return d;
  };
  const int64_t id = *number("SLURM_ARRAY_TASK_ID", true);
  const int64_t min = *number("SLURM_ARRAY_TASK_MIN", true);
  const int64_t count = *number("SLURM_ARRAY_TASK_COUNT", true);
  const int64_t step = number("SLURM_ARRAY_TASK_STEP", false).value_or(1);
  const std::optional<int64_t> max = number("SLURM_ARRAY_TASK_MAX", false);
  if (count < 1 || count > kMaxShards)
    throw InputError(where + "SLURM_ARRAY_TASK_COUNT=" + std::to_string(count) + ": must be in [1, " +
                     std::to_string(kMaxShards) + "]");
  if (step < 1) throw InputError(where + "SLURM_ARRAY_TASK_STEP=" + std::to_string(step) + ": must be ≥ 1");
  const std::string array = "SLURM_ARRAY_TASK_MIN=" + std::to_string(min) + ", SLURM_ARRAY_TASK_STEP=" +
                            std::to_string(step) + ", SLURM_ARRAY_TASK_COUNT=" + std::to_string(count);
  const std::string spaced = " (the array's indices must be MIN, MIN + STEP, …, COUNT of them: --array=0-3, "
                             "1-4 or 1-7:2, not a list with gaps such as 0,5,7; give --shard i/N)";
  if (max && *max != min + (count - 1) * step)
    throw InputError(where + "SLURM_ARRAY_TASK_MAX=" + std::to_string(*max) + " with " + array + spaced);
  if (id < min || (id - min) % step != 0 || (id - min) / step >= count)
    throw InputError(where + "SLURM_ARRAY_TASK_ID=" + std::to_string(id) + " with " + array + spaced);
  return {static_cast<int>((id - min) / step), static_cast<int>(count)};
}

int shard_of(const std::string& hash, int count) {
  if (count < 1) throw std::invalid_argument("shard_of: count < 1");
  uint64_t high = 0;
  const auto r = std::from_chars(hash.data(), hash.data() + std::min<size_t>(hash.size(), 16), high, 16);
  if (hash.size() < 16 || r.ec != std::errc() || r.ptr != hash.data() + 16)
    throw std::invalid_argument("shard_of: not a case hash: '" + hash + "'");
  return static_cast<int>(high % static_cast<uint64_t>(count));
}

Study select_shard(Study s, const Shard& shard) {
  std::erase_if(s.cases, [&](const StudyCase& c) { return shard_of(c.hash, shard.count) != shard.index; });
  return s;
}

std::string to_string(const Shard& shard) { return std::to_string(shard.index) + "/" + std::to_string(shard.count); }

}  // namespace motopt::study
