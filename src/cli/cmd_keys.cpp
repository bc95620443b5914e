// motopt keys: the reference of every case key, from the case schema's declarations.
#include <iostream>

#include "cli/commands.hpp"
#include "problem/case_reader.hpp"

namespace motopt::cli {

void add_keys_command(CLI::App& app) {
  CLI::App* sub = app.add_subcommand(
      "keys", "Print every case-file key (type, default, range, unit, meaning) as a Markdown table");
  sub->callback([] { std::cout << problem::key_reference_markdown(); });
}

}  // namespace motopt::cli
