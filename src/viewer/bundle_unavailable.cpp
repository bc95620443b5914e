// Built instead of the generated viewer_bundle.cpp when CMake found no src/viewer/web/node_modules
// or no node: `motopt view` is then bad input (page.cpp says how to get the bundle).
#include "viewer/bundle.hpp"

namespace motopt::viewer {

bool have_bundle() { return false; }
std::string bundle_js() { return {}; }
std::string bundle_css() { return {}; }

}  // namespace motopt::viewer
