// motopt merge: results databases of one study (the shards of a job array, or any) into one, by
// case hash (src/store/merge.hpp; the rule in src/store/schema.md, "Merging").
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "cli/commands.hpp"
#include "model/stop_signal.hpp"
#include "store/merge.hpp"

namespace motopt::cli {
namespace {

int run_merge(const std::string& out, const std::vector<std::string>& inputs) {
  const store::MergeSummary sum = store::merge(out, inputs);
  for (const std::string& note : sum.notes) std::fprintf(stderr, "motopt: note: %s\n", note.c_str());
  for (const store::MergeCounts& n : sum.inputs)
    std::printf("%s: %d case(s) added, %d replaced by a better result, %d kept; %d study run(s), %d link(s) added\n",
                n.input.c_str(), n.cases_added, n.cases_replaced, n.cases_kept, n.studies_added, n.links_added);
  std::printf("merged %zu of %zu database(s) of study %s into %s%s: %lld case(s), %lld done, %lld failed, %lld pending\n",
              sum.inputs.size(), inputs.size(), sum.study.c_str(), out.c_str(), sum.created ? " (new)" : "",
              static_cast<long long>(sum.cases), static_cast<long long>(sum.done), static_cast<long long>(sum.failed),
              static_cast<long long>(sum.pending));
  if (sum.stopped) {
    std::fprintf(stderr, "motopt: stopped by a signal; the databases listed are merged, the same command merges the rest\n");
    return kExitStopped;
  }
  return 0;
}

}  // namespace

void add_merge_command(CLI::App& app) {
  auto out = std::make_shared<std::string>();
  auto inputs = std::make_shared<std::vector<std::string>>();
  CLI::App* sub =
      app.add_subcommand("merge", "Merge results databases of one study (e.g. the shards of a job array) into one");
  sub->add_option("out", *out, "OUT.sqlite: the database merged into (made when missing)")->required();
  sub->add_option("inputs", *inputs, "IN.sqlite ...: the databases merged (read only, left unchanged)")->required();
  sub->callback([out, inputs] {
    if (const int code = run_merge(*out, *inputs); code != 0) throw ExitCode{code};
  });
}

}  // namespace motopt::cli
