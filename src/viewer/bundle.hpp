#pragma once
// The page's script and style sheet (src/viewer/web, bundled by esbuild), compiled into motopt at
// build time: the generated viewer_bundle.cpp (src/viewer/embed_bundle.cmake) when CMake found
// src/viewer/web/node_modules and node, else bundle_unavailable.cpp.
#include <string>

namespace motopt::viewer {

/// Whether this build holds the bundle (MOTOPT_HAVE_VIEWER).
bool have_bundle();
/// viewer.js: three.js, uPlot and the viewer, one IIFE ("" without the bundle).
std::string bundle_js();
/// viewer.css ("" without the bundle).
std::string bundle_css();

}  // namespace motopt::viewer
