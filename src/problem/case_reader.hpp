#pragma once
// The case schema, declared once per key: a declaration such as
//   c.mu = r.number("mu", 0.7, Range::open_closed(0, kMaxMu), "", "foot–floor Coulomb coefficient");
// reads the key (or takes its default), validates it (type, finiteness, range), writes its
// canonical value into the resolved table the case hash reads, and records its documentation
// (type, default, range, unit, one line). Keys nobody declared are errors. The same declarations
// run without a table (CaseReader::documenting) give the key reference (`motopt keys`).
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <toml++/toml.h>

#include "model/errors.hpp"
#include "model/spatial.hpp"

namespace motopt::problem {

/// A numeric range with open or closed ends; its text is the one errors and docs show: "(0, 1000]".
struct Range {
  double lo = -std::numeric_limits<double>::infinity(), hi = std::numeric_limits<double>::infinity();
  bool lo_open = false, hi_open = false;
  static Range closed(double lo, double hi) { return {lo, hi, false, false}; }
  static Range open_closed(double lo, double hi) { return {lo, hi, true, false}; }
  static Range at_least(double lo) { return {lo, std::numeric_limits<double>::infinity(), false, true}; }
  static Range above(double lo) { return {lo, std::numeric_limits<double>::infinity(), true, true}; }
  static Range magnitude(double max_abs) { return closed(-max_abs, max_abs); }
  bool contains(double v) const;
  std::string text() const;
};

/// One documented key.
struct KeyDoc {
  std::string key;           // dotted path; "[]" stands for any element of an array of tables
  std::string type;
  std::string default_text;  // empty: required
  std::string range;
  std::string unit;
  std::string doc;
};

class CaseReader {
 public:
  /// Reads `doc`; `file` names it in errors; relative paths it gives resolve against `base_dir`.
  CaseReader(const toml::table& doc, const std::string& file, const std::string& base_dir = "");
  /// No table: every declaration returns its default (required keys a neutral value) and records its doc.
  static CaseReader documenting();

  bool is_documenting() const { return shared_->documenting; }
  const std::string& file() const { return shared_->file; }
  /// The directory relative paths of the file resolve against ("" = the working directory).
  const std::string& base_dir() const { return shared_->base_dir; }
  /// This reader's table in the file (null when absent or documenting).
  const toml::table* table() const { return table_; }
  /// Dotted prefix of this reader's keys ("constraints.joint_limits.").
  const std::string& prefix() const { return prefix_; }
  bool contains(const std::string& key) const { return table_ && table_->contains(key); }

  /// The sub-table `name` (which may be absent: its keys take their defaults); `doc` describes it.
  CaseReader section(const std::string& name, const std::string& doc);
  /// Each element of the optional array of tables `name` ([[prefix.name]]); `doc` describes one.
  void each(const std::string& name, const std::string& doc, const std::function<void(CaseReader&)>& element);
  /// Index of this element reader in its array (0 when documenting).
  int element_index() const { return element_index_; }

  bool boolean(const std::string& key, bool fallback, const std::string& doc);
  double number(const std::string& key, double fallback, const Range& range, const std::string& unit,
                const std::string& doc);
  /// A required number.
  double number(const std::string& key, const Range& range, const std::string& unit, const std::string& doc);
  /// A number only when given (not written to the resolved table otherwise).
  std::optional<double> optional_number(const std::string& key, const Range& range, const std::string& unit,
                                        const std::string& doc);
  int integer(const std::string& key, int fallback, int lo, int hi, const std::string& doc);
  std::string string(const std::string& key, const std::string& fallback, const std::string& doc);
  /// A required string.
  std::string string(const std::string& key, const std::string& doc);
  /// A string given, or "" (not written to the resolved table when empty).
  std::string optional_string(const std::string& key, const std::string& doc);
  /// One of `choices`.
  std::string choice(const std::string& key, const std::string& fallback, const std::vector<std::string>& choices,
                     const std::string& doc);
  /// One of `choices`, or `fallback` when absent; written to the resolved table only when given
  /// (a key added later that must leave existing case hashes as they were).
  std::string optional_choice(const std::string& key, const std::string& fallback,
                              const std::vector<std::string>& choices, const std::string& doc);
  /// A list of `size` numbers, each in `each`.
  std::vector<double> numbers(const std::string& key, const std::vector<double>& fallback, size_t size, const Range& each,
                              const std::string& unit, const std::string& doc);
  /// A required list of `size` numbers.
  std::vector<double> numbers(const std::string& key, size_t size, const Range& each, const std::string& unit,
                              const std::string& doc);
  Vector3 vector3(const std::string& key, const Vector3& fallback, const Range& each, const std::string& unit,
                  const std::string& doc);
  Vector3 vector3(const std::string& key, const Range& each, const std::string& unit, const std::string& doc);
  /// A list of lists of `size` strings ([["a", "b"], …]) when given (not written to the resolved
  /// table otherwise, nor when documenting).
  std::optional<std::vector<std::vector<std::string>>> optional_string_lists(const std::string& key, size_t size,
                                                                             const std::string& doc);
  /// A table NAME = number (e.g. joint → degrees), each value in `each`.
  std::map<std::string, double> number_map(const std::string& key, const Range& each, const std::string& unit,
                                           const std::string& doc);
  /// A table NAME = string | number | bool passed through as text (raw solver options); `check`
  /// validates one value (its node, its dotted key, its text).
  std::map<std::string, std::string> text_map(
      const std::string& key, const std::string& doc,
      const std::function<std::string(const toml::node&, const std::string&)>& to_text);
  /// A key read but not part of the case's definition (name, description): not in the resolved table.
  void informative_string(const std::string& key, const std::string& doc);

  /// Replaces a key's canonical value in the resolved table (a normalized vector).
  void set_resolved(const std::string& key, const toml::array& value);
  /// The error "FILE:LINE: key 'PREFIX.KEY': problem", at the key's line when present, else the table's.
  InputError error(const std::string& key, const std::string& problem) const;

  /// Keys of the file no declaration read: the first one is an error listing what its table allows.
  void check_unknown_keys() const;
  /// Drops sections of the resolved table in which nothing was written (a family whose keys are all
  /// absent optional ones), so that adding such a family leaves every existing case's hash as it was.
  void prune_empty_sections();
  /// The resolved table (every declared key with its value or default).
  const toml::table& resolved() const { return *out_; }
  /// Every declaration so far, in order (documenting mode: the key reference).
  const std::vector<KeyDoc>& docs() const { return shared_->docs; }

 private:
  struct Shared {
    std::string file;
    std::string base_dir;
    bool documenting = false;
    std::vector<KeyDoc> docs;
    std::set<std::string> documented;   // keys already in docs (array elements document once)
    std::set<std::string> declared;     // PREFIX.KEY as read, with indices
    std::set<std::string> open_tables;  // tables whose keys are free (maps)
    std::vector<std::vector<std::string>> sections;  // paths of the sections made in the resolved table
    toml::table resolved;
  };
  CaseReader() = default;
  const toml::node* node(const std::string& key) const;
  void declare(const std::string& key, const std::string& type, const std::string& default_text,
               const std::string& range, const std::string& unit, const std::string& doc);
  template <class T>
  void write(const std::string& key, T&& value);
  double read_number(const std::string& key, const toml::node& n) const;
  std::vector<double> read_numbers(const std::string& key, size_t size, const Range& each, const std::string& unit) const;
  void check_range(const std::string& key, double v, const Range& range, const std::string& unit) const;

  std::shared_ptr<Shared> shared_;
  const toml::table* table_ = nullptr;
  toml::table* out_ = nullptr;
  std::string prefix_, doc_prefix_;
  std::vector<std::string> path_;  // this reader's section path in the resolved table
  int element_index_ = 0;
};

/// Every case key (all families and criteria), from the declarations (problem/case.cpp).
std::vector<KeyDoc> case_keys();
/// The key reference as a Markdown table, from case_keys().
std::string key_reference_markdown();

}  // namespace motopt::problem
