// The store's prepared statements (src/store/store*.cpp): RAII, typed binds, and a busy database reported as
// a runtime failure naming the file.
#pragma once

#include <sqlite3.h>

#include <string>

#include "core/error.hpp"
#include "store/store.hpp"

namespace motionlab::store::detail {

// Another process kept the store locked past the busy timeout: a runtime failure (exit 1), never "not a
// usable database".
class StoreBusy : public RuntimeFailure {
 public:
  using RuntimeFailure::RuntimeFailure;
};

// What a command says when another process keeps the store locked past the busy timeout.
inline std::string locked_message(sqlite3* db) {
  const char* f = sqlite3_db_filename(db, "main");
  return std::string(f && *f ? f : "the results database") + ": locked by another process for more than " +
         std::to_string(busy_timeout_ms() / 1000) +
         " s (a long write, or a process stopped inside a transaction); try again later (MOTIONLAB_DB_BUSY_TIMEOUT sets the wait, s)";
}

// A prepared statement with RAII and typed binds.
class Stmt {
 public:
  Stmt(sqlite3* db, const std::string& sql) : db_(db) {
    if (const int rc = sqlite3_prepare_v2(db, sql.c_str(), -1, &s_, nullptr); rc != SQLITE_OK) {
      if (rc == SQLITE_BUSY || rc == SQLITE_LOCKED) throw StoreBusy(locked_message(db));
      throw RuntimeFailure(std::string("sqlite: ") + sqlite3_errmsg(db) + " in: " + sql);
    }
  }
  ~Stmt() { sqlite3_finalize(s_); }
  Stmt& bind(int i, const std::string& v) {
    sqlite3_bind_text(s_, i, v.c_str(), int(v.size()), SQLITE_TRANSIENT);
    return *this;
  }
  Stmt& bind(int i, double v) {
    sqlite3_bind_double(s_, i, v);
    return *this;
  }
  Stmt& bind(int i, int v) {
    sqlite3_bind_int(s_, i, v);
    return *this;
  }
  Stmt& bind_null(int i) {
    sqlite3_bind_null(s_, i);
    return *this;
  }
  bool step() {
    const int rc = sqlite3_step(s_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    if (rc == SQLITE_BUSY || rc == SQLITE_LOCKED) throw StoreBusy(locked_message(db_));
    throw RuntimeFailure(std::string("sqlite: ") + sqlite3_errmsg(db_));
  }
  std::string text(int c) const {
    const auto* t = sqlite3_column_text(s_, c);
    return t ? reinterpret_cast<const char*>(t) : "";
  }
  double real(int c) const { return sqlite3_column_double(s_, c); }
  int integer(int c) const { return sqlite3_column_int(s_, c); }
  long long integer64(int c) const { return sqlite3_column_int64(s_, c); }
  int columns() const { return sqlite3_column_count(s_); }
  std::string column_name(int c) const { return sqlite3_column_name(s_, c); }
  bool is_null(int c) const { return sqlite3_column_type(s_, c) == SQLITE_NULL; }
  bool is_integer(int c) const { return sqlite3_column_type(s_, c) == SQLITE_INTEGER; }
  bool is_real(int c) const { return sqlite3_column_type(s_, c) == SQLITE_FLOAT; }

 private:
  sqlite3* db_;
  sqlite3_stmt* s_ = nullptr;
};

}  // namespace motionlab::store::detail
