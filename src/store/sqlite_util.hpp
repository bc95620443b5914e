#pragma once
// The store layer's SQLite plumbing, shared by database.cpp and merge.cpp (not for other layers):
// errors as exceptions naming the file, checked statements, transactions that roll back.
#include <sqlite3.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>

#include "model/errors.hpp"

namespace motopt::store::sqlite_util {

inline std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

/// A column name as an SQL identifier: in double quotes, every '"' doubled.
inline std::string quote_identifier(const std::string& name) {
  std::string q = "\"";
  for (char c : name) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

/// Turns a failed SQLite call into an exception. Lock and file-format errors are the user's
/// (InputError naming the file), the rest are bugs or the system's.
[[noreturn]] inline void fail(sqlite3* db, int rc, const std::string& path, const std::string& what) {
  const std::string msg = db ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
  switch (rc & 0xff) {
    case SQLITE_BUSY:
    case SQLITE_LOCKED:
      throw InputError(path + ": database is locked by another process");
    case SQLITE_NOTADB:
    case SQLITE_CORRUPT:
      throw InputError(path + ": not a motopt results database (" + msg + ")");
    case SQLITE_CANTOPEN:
    case SQLITE_PERM:
    case SQLITE_READONLY:
    case SQLITE_IOERR:
    case SQLITE_FULL:
    case SQLITE_AUTH:
      throw InputError(path + ": " + what + ": " + msg);
    default:
      throw std::runtime_error(path + ": " + what + ": " + msg);
  }
}

inline void check(sqlite3* db, int rc, const std::string& path, const std::string& what) {
  if (rc != SQLITE_OK) fail(db, rc, path, what);
}

inline void exec(sqlite3* db, const std::string& sql, const std::string& path) {
  check(db, sqlite3_exec(db, sql.c_str(), nullptr, nullptr, nullptr), path, sql.substr(0, sql.find('\n')));
}

/// A prepared statement; every bind and step is checked.
class Statement {
 public:
  Statement(sqlite3* db, const std::string& sql, const std::string& path) : db_(db), path_(path), sql_(sql) {
    check(db, sqlite3_prepare_v2(db, sql.c_str(), static_cast<int>(sql.size()), &s_, nullptr), path, "prepare");
  }
  ~Statement() { sqlite3_finalize(s_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  Statement& bind(int i, int64_t v) { return checked(sqlite3_bind_int64(s_, i, v)); }
  Statement& bind(int i, int v) { return bind(i, static_cast<int64_t>(v)); }
  Statement& bind(int i, bool v) { return bind(i, static_cast<int64_t>(v ? 1 : 0)); }
  /// NaN is stored as NULL (SQLite has no NaN).
  Statement& bind(int i, double v) {
    return checked(std::isnan(v) ? sqlite3_bind_null(s_, i) : sqlite3_bind_double(s_, i, v));
  }
  Statement& bind(int i, const std::string& v) {
    return checked(sqlite3_bind_text(s_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT));
  }
  Statement& bind(int i, const char* v) { return bind(i, std::string(v)); }
  Statement& bind_null(int i) { return checked(sqlite3_bind_null(s_, i)); }
  /// A value of another statement, its storage class and bits kept (merge copies rows so).
  Statement& bind(int i, sqlite3_value* v) { return checked(sqlite3_bind_value(s_, i, v)); }
  /// An empty string as NULL.
  Statement& bind_or_null(int i, const std::string& v) { return v.empty() ? bind_null(i) : bind(i, v); }

  /// True when a row is ready, false when the statement is done.
  bool step() {
    const int rc = sqlite3_step(s_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    fail(db_, rc, path_, "step '" + sql_.substr(0, 60) + "'");
  }
  void run() {
    while (step()) {
    }
  }
  void reset() {
    sqlite3_reset(s_);
    check(db_, sqlite3_clear_bindings(s_), path_, "clear bindings");
  }

  bool is_null(int c) const { return sqlite3_column_type(s_, c) == SQLITE_NULL; }
  int64_t integer(int c) const { return sqlite3_column_int64(s_, c); }
  /// NULL as NaN.
  double real(int c) const {
    return is_null(c) ? std::numeric_limits<double>::quiet_NaN() : sqlite3_column_double(s_, c);
  }
  std::string text(int c) const {
    const auto* p = sqlite3_column_text(s_, c);
    return p ? std::string(reinterpret_cast<const char*>(p), static_cast<size_t>(sqlite3_column_bytes(s_, c)))
             : std::string();
  }
  sqlite3_value* value(int c) const { return sqlite3_column_value(s_, c); }
  sqlite3_stmt* handle() const { return s_; }

 private:
  Statement& checked(int rc) {
    check(db_, rc, path_, "bind");
    return *this;
  }
  sqlite3* db_;
  const std::string& path_;
  std::string sql_;
  sqlite3_stmt* s_ = nullptr;
};

/// BEGIN IMMEDIATE (the write lock at once; a plain BEGIN for a read-only transaction) … COMMIT;
/// rolled back when left by an exception.
class Transaction {
 public:
  Transaction(sqlite3* db, const std::string& path, bool write = true) : db_(db), path_(path) {
    exec(db, write ? "BEGIN IMMEDIATE" : "BEGIN", path);
  }
  ~Transaction() {
    if (!done_) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
  }
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  void commit() {
    exec(db_, "COMMIT", path_);
    done_ = true;
  }

 private:
  sqlite3* db_;
  const std::string& path_;
  bool done_ = false;
};

}  // namespace motopt::store::sqlite_util
