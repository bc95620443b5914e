// motopt view: stored cases → one self-contained HTML page (src/viewer, README "Seeing a motion").
#include <cstdio>
#include <filesystem>
#include <memory>

#include "cli/commands.hpp"
#include "cli/output.hpp"
#include "model/errors.hpp"
#include "store/database.hpp"
#include "viewer/page.hpp"

namespace motopt::cli {
namespace {

struct ViewOptions {
  std::string db, out;
  std::vector<std::string> cases;
  double rate = viewer::kDefaultRateHz;
};

/// <db folder>/<db stem>_view_<id>_<id>….html
std::string default_out(const std::string& db, const std::vector<int64_t>& ids) {
  const std::filesystem::path p(db);
  std::string name = p.stem().string() + "_view";
  for (int64_t id : ids) name += "_" + std::to_string(id);
  return (p.parent_path() / (name + ".html")).string();
}

void run_view(const ViewOptions& o) {
  viewer::check_view_rate(o.rate);
  viewer::require_bundle();
  store::Database db = store::Database::open(o.db, store::Access::kReadOnly);
  std::vector<int64_t> ids;
  const nlohmann::ordered_json view = viewer::view_data(db, o.cases, o.rate, &ids);
  const std::string html = viewer::page_html(view);
  const std::string out = o.out.empty() ? default_out(o.db, ids) : o.out;
  std::error_code ec;
  if (out != "-" && std::filesystem::equivalent(out, o.db, ec))
    throw InputError("--out " + out + ": is the database itself");
  // Everything is computed before a file is opened, and the page goes to OUT.part, renamed to OUT
  // once whole: a bad case or a failed write leaves no file behind and a former OUT as it was.
  const bool to_stdout = out == "-";
  if (!to_stdout && std::filesystem::is_directory(out, ec)) throw InputError("--out " + out + ": is a folder, not a file");
  const std::string part = to_stdout ? out : out + ".part";
  try {
    OutputFile file(part, "--out");
    file.stream() << html;
    file.close();
    if (!to_stdout) {
      std::filesystem::rename(part, out, ec);
      if (ec) throw InputError("--out " + out + ": cannot write (" + ec.message() + ")");
    }
  } catch (...) {
    if (!to_stdout) std::filesystem::remove(part, ec);
    throw;
  }
  size_t frames = 0;
  for (const auto& c : view["cases"]) frames = std::max(frames, c["frames"]["t"].size());
  std::fprintf(to_stdout ? stderr : stdout, "wrote %s (%zu case%s, up to %zu frames at %g Hz, %.1f MB)\n",
               to_stdout ? "the page to standard output" : out.c_str(), ids.size(), ids.size() == 1 ? "" : "s",
               frames, o.rate, html.size() / 1e6);
}

}  // namespace

void add_view_command(CLI::App& app) {
  auto o = std::make_shared<ViewOptions>();
  CLI::App* sub = app.add_subcommand(
      "view", "Write one self-contained HTML page showing stored cases' motions in 3D, with their charts");
  sub->add_option("db", o->db, "results database (.sqlite), opened read-only")->required();
  sub->add_option("cases", o->cases, "case ids, or at least 6 hex digits of their hashes; several share one clock")
      ->required();
  sub->add_option("--out", o->out,
                  "the HTML file (default: beside the database, <stem>_view_<ids>.html); - for standard output");
  sub->add_option("--rate", o->rate, "frames per second of motion the page holds (at most 500)")->capture_default_str();
  sub->callback([o] { run_view(*o); });
}

}  // namespace motopt::cli
