#pragma once
// Strict check of a URDF's XML (TinyXML2) before urdfdom reads it. urdfdom is lenient: it keeps
// only the first of repeated elements, defaults a missing <limit lower/upper> to 0, overwrites the
// parent of a link that has two, and never bounds a number. Everything urdfdom reads as a number
// is checked here (syntax, count, finiteness, magnitude), and so is the link/joint tree, so that
// urdfdom and the loader only ever see a valid tree of bounded size.
#include <string>
#include <vector>

#include "model/limits.hpp"

namespace motopt::urdf_check {

/// What the check found, for the loader to cross-check urdfdom's reading against.
struct Summary {
  int links = 0;
  int joints = 0;
  std::vector<std::string> joint_order;  // every joint's name, in the file's order
};

/// Checks the URDF text read from `file`; throws InputError "FILE:LINE: element: problem" naming
/// the link or joint and the attribute on the first problem found.
Summary check_urdf_text(const std::string& file, const std::string& text);

}  // namespace motopt::urdf_check
