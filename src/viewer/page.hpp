#pragma once
// `motopt view`: stored cases → the MOTOPT_VIEW object (format "motopt-view" v1, src/viewer/README.md)
// → one self-contained HTML page with the bundled script (bundle.hpp). Everything physical is
// computed here from the stored optimum; the page only draws.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "solver/solve.hpp"
#include "store/database.hpp"

namespace motopt::viewer {

inline constexpr double kDefaultRateHz = 60.0;
/// The page holds every frame of every case: at most 500 Hz (a 2 ms step, finer than any screen).
inline constexpr double kMaxRateHz = 500.0;
/// Frames of one case at most (60 Hz over 500 s), so that a long tf cannot make a gigabyte page.
inline constexpr int kMaxFrames = 30000;
/// Capsule fallback of a link without a drawable visual: radius = kCapsuleRadiusFraction × its
/// longest segment, within [kCapsuleRadiusMin, kCapsuleRadiusMax] m.
inline constexpr double kCapsuleRadiusFraction = 0.08, kCapsuleRadiusMin = 0.02, kCapsuleRadiusMax = 0.04;

/// `rate` (Hz) for the view: in (0, kMaxRateHz]. Throws InputError naming --rate.
void check_view_rate(double rate);

/// The contract's `links` of a robot: every link (model.links order), its parent and visuals; a
/// link with no box, cylinder or sphere (none, or meshes only: the page cannot read files) gets
/// capsules from its origin to each URDF child link's origin, or a sphere at a leaf.
nlohmann::ordered_json links_json(const Model& model);

/// One Case object of the contract for a stored case: its robot and problem rebuilt from the
/// stored case TOML, its optimum sampled at t = i/rate. `key` is the case as the user named it,
/// `log` its iteration log (Database::iteration_log). Throws InputError for a case without a
/// trajectory, a robot that no longer matches it, or more than kMaxFrames frames.
nlohmann::ordered_json case_view(const std::string& db_path, const store::StoredCase& sc, const std::string& key,
                                 const std::vector<solver::IterationLog>& log, double rate);

/// The whole MOTOPT_VIEW object for cases `keys` of the database (ids or hash prefixes, each case
/// once). Throws InputError for an unknown, repeated or unsolved case. `ids`, when given, receives
/// the cases' ids in the order of `keys`.
nlohmann::ordered_json view_data(store::Database& db, const std::vector<std::string>& keys, double rate,
                                 std::vector<int64_t>* ids = nullptr);

/// Throws InputError when motopt was built without the page's bundle (bundle.hpp), saying how to
/// get it.
void require_bundle();

/// The HTML page: `css` in a <style>, the view data in `window.MOTOPT_VIEW` (every '<' written as
/// \u003c, so no text of the data can end its script), then `js` ("</script" and "</style" in them
/// written "<\/…").
std::string page_html(const nlohmann::ordered_json& view, const std::string& js, const std::string& css);
/// page_html with this build's bundle; require_bundle() first.
std::string page_html(const nlohmann::ordered_json& view);

}  // namespace motopt::viewer
