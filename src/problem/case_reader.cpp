#include "problem/case_reader.hpp"

#include <algorithm>
#include <cmath>

#include "model/toml_util.hpp"

namespace motopt::problem {
namespace tu = toml_util;

bool Range::contains(double v) const {
  return (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
}

std::string Range::text() const {
  const bool no_lo = std::isinf(lo), no_hi = std::isinf(hi);
  if (no_lo && no_hi) return "";
  if (no_hi) return (lo_open ? "> " : "≥ ") + tu::number_text(lo);
  if (no_lo) return (hi_open ? "< " : "≤ ") + tu::number_text(hi);
  return std::string(lo_open ? "(" : "[") + tu::number_text(lo) + ", " + tu::number_text(hi) + (hi_open ? ")" : "]");
}

namespace {
std::string with_unit(const std::string& text, const std::string& unit) { return unit.empty() ? text : text + " " + unit; }
std::string list_text(const std::vector<double>& v) {
  std::string s = "[";
  for (size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + tu::number_text(v[i]);
  return s + "]";
}
}  // namespace

CaseReader::CaseReader(const toml::table& doc, const std::string& file, const std::string& base_dir)
    : shared_(std::make_shared<Shared>()) {
  shared_->file = file;
  shared_->base_dir = base_dir;
  table_ = &doc;
  out_ = &shared_->resolved;
}

CaseReader CaseReader::documenting() {
  CaseReader r;
  r.shared_ = std::make_shared<Shared>();
  r.shared_->documenting = true;
  r.out_ = &r.shared_->resolved;
  return r;
}

const toml::node* CaseReader::node(const std::string& key) const { return table_ ? table_->get(key) : nullptr; }

InputError CaseReader::error(const std::string& key, const std::string& problem) const {
  const toml::node* n = node(key);
  return tu::key_error(shared_->file, n ? n : table_, prefix_ + key, problem);
}

void CaseReader::declare(const std::string& key, const std::string& type, const std::string& default_text,
                         const std::string& range, const std::string& unit, const std::string& doc) {
  shared_->declared.insert(prefix_ + key);
  const std::string documented = doc_prefix_ + key;
  if (shared_->documented.insert(documented).second)
    shared_->docs.push_back({documented, type, default_text, range, unit, doc});
}

template <class T>
void CaseReader::write(const std::string& key, T&& value) {
  if (!shared_->documenting && out_) out_->insert_or_assign(key, std::forward<T>(value));
}

void CaseReader::set_resolved(const std::string& key, const toml::array& value) { write(key, value); }

CaseReader CaseReader::section(const std::string& name, const std::string& doc) {
  declare(name, "table", "", "", "", doc);
  CaseReader r = *this;
  r.prefix_ = prefix_ + name + ".";
  r.doc_prefix_ = doc_prefix_ + name + ".";
  r.table_ = nullptr;
  if (const toml::node* n = node(name)) {
    r.table_ = n->as_table();
    if (!r.table_) throw error(name, "expected a table");
  }
  r.path_.push_back(name);
  if (!shared_->documenting) {
    if (!out_->contains(name)) {
      out_->insert(name, toml::table{});
      shared_->sections.push_back(r.path_);
    }
    r.out_ = out_->get_as<toml::table>(name);
  }
  return r;
}

void CaseReader::each(const std::string& name, const std::string& doc, const std::function<void(CaseReader&)>& element) {
  declare(name, "array of tables", "none", "", "", doc);
  CaseReader r = *this;
  r.doc_prefix_ = doc_prefix_ + name + "[].";
  if (shared_->documenting) {
    r.prefix_ = r.doc_prefix_;
    r.table_ = nullptr;
    element(r);
    return;
  }
  const toml::node* n = node(name);
  if (!n) return;
  const toml::array* a = n->as_array();
  if (!a || !a->is_array_of_tables())
    throw error(name, "expected an array of tables ([[" + prefix_ + name + "]])");
  toml::array out;
  for (size_t i = 0; i < a->size(); ++i) out.push_back(toml::table{});
  out_->insert_or_assign(name, std::move(out));
  toml::array* written = out_->get_as<toml::array>(name);
  for (size_t i = 0; i < a->size(); ++i) {
    r.prefix_ = prefix_ + name + "[" + std::to_string(i) + "].";
    r.table_ = (*a)[i].as_table();
    r.out_ = (*written)[i].as_table();
    r.element_index_ = static_cast<int>(i);
    element(r);
  }
}

double CaseReader::read_number(const std::string& key, const toml::node& n) const {
  double v;
  if (auto d = n.as_floating_point()) v = d->get();
  else if (auto i = n.as_integer()) v = static_cast<double>(i->get());
  else throw error(key, "expected a number");
  if (!std::isfinite(v)) throw error(key, "not a finite number");
  return v;
}

void CaseReader::check_range(const std::string& key, double v, const Range& range, const std::string& unit) const {
  if (!range.contains(v))
    throw error(key, "must be " + std::string(std::isinf(range.lo) || std::isinf(range.hi) ? "" : "in ") +
                         with_unit(range.text(), unit) + ", got " + tu::number_text(v));
}

bool CaseReader::boolean(const std::string& key, bool fallback, const std::string& doc) {
  declare(key, "bool", fallback ? "true" : "false", "", "", doc);
  bool v = fallback;
  if (const toml::node* n = node(key)) {
    auto b = n->as_boolean();
    if (!b) throw error(key, "expected true or false");
    v = b->get();
  }
  write(key, v);
  return v;
}

double CaseReader::number(const std::string& key, double fallback, const Range& range, const std::string& unit,
                          const std::string& doc) {
  declare(key, "number", tu::number_text(fallback), range.text(), unit, doc);
  double v = fallback;
  if (const toml::node* n = node(key)) {
    v = read_number(key, *n);
    check_range(key, v, range, unit);
  }
  write(key, v);
  return v;
}

double CaseReader::number(const std::string& key, const Range& range, const std::string& unit, const std::string& doc) {
  declare(key, "number", "", range.text(), unit, doc);
  if (shared_->documenting) return std::isfinite(range.lo) ? range.lo : 0.0;
  const toml::node* n = node(key);
  if (!n) throw error(key, "missing");
  const double v = read_number(key, *n);
  check_range(key, v, range, unit);
  write(key, v);
  return v;
}

std::optional<double> CaseReader::optional_number(const std::string& key, const Range& range, const std::string& unit,
                                                  const std::string& doc) {
  declare(key, "number", "none", range.text(), unit, doc);
  const toml::node* n = node(key);
  if (!n) return std::nullopt;
  const double v = read_number(key, *n);
  check_range(key, v, range, unit);
  write(key, v);
  return v;
}

int CaseReader::integer(const std::string& key, int fallback, int lo, int hi, const std::string& doc) {
  declare(key, "integer", std::to_string(fallback), "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]", "", doc);
  int v = fallback;
  if (table_ && table_->contains(key)) v = tu::get_int_in(shared_->file, *table_, prefix_, key, lo, hi);
  write(key, v);
  return v;
}

std::string CaseReader::string(const std::string& key, const std::string& fallback, const std::string& doc) {
  declare(key, "string", "\"" + fallback + "\"", "", "", doc);
  std::string v = fallback;
  if (const toml::node* n = node(key)) {
    auto s = n->as_string();
    if (!s) throw error(key, "expected a string");
    v = s->get();
  }
  write(key, v);
  return v;
}

std::string CaseReader::string(const std::string& key, const std::string& doc) {
  declare(key, "string", "", "", "", doc);
  if (shared_->documenting) return "";
  const toml::node* n = node(key);
  if (!n) throw error(key, "missing");
  auto s = n->as_string();
  if (!s) throw error(key, "expected a string");
  write(key, s->get());
  return s->get();
}

std::string CaseReader::optional_string(const std::string& key, const std::string& doc) {
  declare(key, "string", "none", "", "", doc);
  const toml::node* n = node(key);
  if (!n) return "";
  auto s = n->as_string();
  if (!s) throw error(key, "expected a string");
  if (!s->get().empty()) write(key, s->get());
  return s->get();
}

std::string CaseReader::choice(const std::string& key, const std::string& fallback,
                               const std::vector<std::string>& choices, const std::string& doc) {
  const std::string v = optional_choice(key, fallback, choices, doc);
  write(key, v);
  return v;
}

std::string CaseReader::optional_choice(const std::string& key, const std::string& fallback,
                                        const std::vector<std::string>& choices, const std::string& doc) {
  std::string names;
  for (size_t i = 0; i < choices.size(); ++i)
    names += (i == 0 ? "" : i + 1 == choices.size() ? " or " : ", ") + ("\"" + choices[i] + "\"");
  declare(key, "string", "\"" + fallback + "\"", names, "", doc);
  const toml::node* n = node(key);
  if (!n) return fallback;
  auto s = n->as_string();
  if (!s || std::find(choices.begin(), choices.end(), s->get()) == choices.end()) throw error(key, "expected " + names);
  write(key, s->get());
  return s->get();
}

std::vector<double> CaseReader::read_numbers(const std::string& key, size_t size, const Range& each,
                                             const std::string& unit) const {
  const toml::node* n = node(key);
  const std::vector<double> v = tu::get_number_list(shared_->file, *table_, prefix_, key);
  if (size > 0 && v.size() != size) throw error(key, "expected " + std::to_string(size) + " numbers");
  for (double x : v)
    if (!each.contains(x))
      throw tu::key_error(shared_->file, n, prefix_ + key,
                          std::isinf(each.lo) || std::isinf(each.hi) || each.lo != -each.hi
                              ? "each value must be in " + with_unit(each.text(), unit) + ", got " + tu::number_text(x)
                              : "|value| must be at most " + with_unit(tu::number_text(each.hi), unit) + ", got " +
                                    tu::number_text(x));
  return v;
}

std::vector<double> CaseReader::numbers(const std::string& key, const std::vector<double>& fallback, size_t size,
                                        const Range& each, const std::string& unit, const std::string& doc) {
  declare(key, "list of " + std::to_string(size) + " numbers", list_text(fallback), each.text(), unit, doc);
  std::vector<double> v = fallback;
  if (node(key)) v = read_numbers(key, size, each, unit);
  toml::array a;
  for (double x : v) a.push_back(x);
  write(key, std::move(a));
  return v;
}

std::vector<double> CaseReader::numbers(const std::string& key, size_t size, const Range& each, const std::string& unit,
                                        const std::string& doc) {
  declare(key, "list of " + std::to_string(size) + " numbers", "", each.text(), unit, doc);
  if (shared_->documenting) return std::vector<double>(size, 0.0);
  if (!node(key)) throw error(key, "missing");
  const std::vector<double> v = read_numbers(key, size, each, unit);
  toml::array a;
  for (double x : v) a.push_back(x);
  write(key, std::move(a));
  return v;
}

Vector3 CaseReader::vector3(const std::string& key, const Vector3& fallback, const Range& each, const std::string& unit,
                            const std::string& doc) {
  const auto v = numbers(key, {fallback.x(), fallback.y(), fallback.z()}, 3, each, unit, doc);
  return {v[0], v[1], v[2]};
}

Vector3 CaseReader::vector3(const std::string& key, const Range& each, const std::string& unit, const std::string& doc) {
  const auto v = numbers(key, 3, each, unit, doc);
  return {v[0], v[1], v[2]};
}

std::optional<std::vector<std::vector<std::string>>> CaseReader::optional_string_lists(const std::string& key,
                                                                                         size_t size,
                                                                                         const std::string& doc) {
  declare(key, "list of lists of " + std::to_string(size) + " strings", "none", "", "", doc);
  const toml::node* n = node(key);
  if (!n) return std::nullopt;
  const toml::array* a = n->as_array();
  const std::string shape = "expected a list of lists of " + std::to_string(size) + " strings";
  if (!a) throw error(key, shape);
  std::vector<std::vector<std::string>> out;
  toml::array resolved;
  for (size_t i = 0; i < a->size(); ++i) {
    const toml::array* e = (*a)[i].as_array();
    if (!e || e->size() != size || !std::all_of(e->begin(), e->end(), [](const toml::node& s) { return s.is_string(); }))
      throw tu::key_error(shared_->file, &(*a)[i], prefix_ + key + "[" + std::to_string(i) + "]", shape);
    std::vector<std::string> v;
    toml::array r;
    for (const toml::node& s : *e) v.push_back(s.as_string()->get()), r.push_back(v.back());
    out.push_back(std::move(v));
    resolved.push_back(std::move(r));
  }
  write(key, std::move(resolved));
  return out;
}

std::map<std::string, double> CaseReader::number_map(const std::string& key, const Range& each, const std::string& unit,
                                                      const std::string& doc) {
  declare(key, "table NAME = number", "{}", each.text(), unit, doc);
  shared_->open_tables.insert(prefix_ + key);
  std::map<std::string, double> out;
  toml::table resolved;
  if (node(key)) {
    const toml::table& m = tu::get_table(shared_->file, *table_, prefix_, key);
    for (const auto& [k, v] : m) {
      const std::string name(k.str());
      const double x = tu::get_number(shared_->file, m, prefix_ + key + ".", name);
      if (!each.contains(x))
        throw tu::key_error(shared_->file, &v, prefix_ + key + "." + name,
                            "|value| must be at most " + with_unit(tu::number_text(each.hi), unit) + ", got " +
                                tu::number_text(x));
      out[name] = x;
      resolved.insert(name, x);
    }
  }
  write(key, std::move(resolved));
  return out;
}

std::map<std::string, std::string> CaseReader::text_map(
    const std::string& key, const std::string& doc,
    const std::function<std::string(const toml::node&, const std::string&)>& to_text) {
  declare(key, "table NAME = value", "{}", "", "", doc);
  shared_->open_tables.insert(prefix_ + key);
  std::map<std::string, std::string> out;
  toml::table resolved;
  if (node(key)) {
    const toml::table& m = tu::get_table(shared_->file, *table_, prefix_, key);
    for (const auto& [k, v] : m) {
      const std::string name(k.str());
      out[name] = to_text(v, prefix_ + key + "." + name);
      resolved.insert(name, out[name]);
    }
  }
  write(key, std::move(resolved));
  return out;
}

void CaseReader::informative_string(const std::string& key, const std::string& doc) {
  declare(key, "string", "none", "", "", doc);
  if (const toml::node* n = node(key); n && !n->as_string()) throw error(key, "expected a string");
}

void CaseReader::prune_empty_sections() {
  // Deepest first: a section left empty by pruning its own empty sections goes too.
  std::vector<std::vector<std::string>> paths = shared_->sections;
  std::sort(paths.begin(), paths.end(), [](const auto& a, const auto& b) { return a.size() > b.size(); });
  for (const auto& path : paths) {
    toml::table* parent = &shared_->resolved;
    for (size_t i = 0; i + 1 < path.size() && parent; ++i) parent = parent->get_as<toml::table>(path[i]);
    if (!parent) continue;
    if (const toml::table* t = parent->get_as<toml::table>(path.back()); t && t->empty()) parent->erase(path.back());
  }
}

void CaseReader::check_unknown_keys() const {
  if (shared_->documenting) return;
  const std::set<std::string>& declared = shared_->declared;
  std::function<void(const toml::table&, const std::string&)> walk = [&](const toml::table& t, const std::string& prefix) {
    for (const auto& [k, v] : t) {
      const std::string full = prefix + std::string(k.str());
      if (shared_->open_tables.count(full)) continue;
      if (!declared.count(full)) {
        std::string allowed;
        for (const std::string& d : declared)
          if (d.size() > prefix.size() && d.compare(0, prefix.size(), prefix) == 0) {
            const std::string rest = d.substr(prefix.size());
            if (rest.find_first_of(".[") == std::string::npos) allowed += (allowed.empty() ? "" : ", ") + rest;
          }
        throw tu::key_error(shared_->file, &v, full, "unknown key (expected one of: " + allowed + ")");
      }
      if (const toml::table* sub = v.as_table()) walk(*sub, full + ".");
      if (const toml::array* a = v.as_array(); a && a->is_array_of_tables())
        for (size_t i = 0; i < a->size(); ++i) walk(*(*a)[i].as_table(), full + "[" + std::to_string(i) + "].");
    }
  };
  if (table_) walk(*table_, prefix_);
}

}  // namespace motopt::problem
