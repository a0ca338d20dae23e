// Row codecs of the SQL store (every engine): each table's columns are listed once, as a table of
// (column name, record field), and the SELECT column lists, INSERT statements, binds and
// row reads of every entity come from that one list, so they cannot disagree. Also the
// page-token and page-size rules shared by the listings. Internal.
#ifndef CALIB_STORAGE_SRC_ROW_CODEC_H_
#define CALIB_STORAGE_SRC_ROW_CODEC_H_

#include <cstdint>
#include <span>
#include <string>
#include <type_traits>
#include <utility>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/string_view.h"
#include "calib/base/status_macros.h"
#include "calib/storage/records.h"
#include "calib/storage/store.h"
#include "sql_connection.h"

namespace calib::storage {

// One column of a table and how it maps to a field of record R.
template <typename R>
struct Column {
  const char* name;
  // Reads column `c` of the current row into `r`; DataLoss for a corrupt value.
  absl::Status (*read)(const Stmt& s, int c, R& r);
  // Binds the field of `r` to parameter `i`.
  void (*bind)(Stmt& s, int i, const R& r);
};

// A table: its name and its columns (in SELECT / INSERT order).
template <typename R>
struct Table {
  const char* name;
  std::span<const Column<R>> columns;
};

namespace row_codec_internal {

template <typename M>
struct MemberOf;
template <typename R, typename T>
struct MemberOf<T R::*> {
  using Record = R;
  using Type = T;
};

template <typename T>
T ColumnValue(const Stmt& s, int c) {
  if constexpr (std::is_same_v<T, std::string>) {
    return s.Text(c);
  } else if constexpr (std::is_same_v<T, bool>) {
    return s.Int(c) != 0;
  } else if constexpr (std::is_floating_point_v<T>) {
    return static_cast<T>(s.Double(c));
  } else {  // integers and enums
    return static_cast<T>(s.Int(c));
  }
}

template <typename T>
void BindValue(Stmt& s, int i, const T& v) {
  if constexpr (std::is_same_v<T, std::string>) {
    s.Bind(i, v);
  } else if constexpr (std::is_floating_point_v<T>) {
    s.Bind(i, static_cast<double>(v));
  } else {  // integers, bool and enums
    s.Bind(i, static_cast<int64_t>(v));
  }
}

}  // namespace row_codec_internal

// Column `name` holding field `Member` (strings as TEXT; numbers, enums and bool as
// INTEGER or REAL).
template <auto Member>
constexpr auto Field(const char* name) {
  using M = row_codec_internal::MemberOf<decltype(Member)>;
  using R = typename M::Record;
  using T = typename M::Type;
  return Column<R>{
      name,
      [](const Stmt& s, int c, R& r) {
        r.*Member = row_codec_internal::ColumnValue<T>(s, c);
        return absl::OkStatus();
      },
      [](Stmt& s, int i, const R& r) { row_codec_internal::BindValue(s, i, r.*Member); }};
}

// Column `name` holding the opaque bytes of std::string field `Member` as a BLOB.
template <auto Member>
constexpr auto BlobField(const char* name) {
  using R = typename row_codec_internal::MemberOf<decltype(Member)>::Record;
  return Column<R>{name,
                   [](const Stmt& s, int c, R& r) {
                     r.*Member = s.Blob(c);
                     return absl::OkStatus();
                   },
                   [](Stmt& s, int i, const R& r) { s.BindBlob(i, r.*Member); }};
}

// The tables of the store (columns of schema version kLatestSchemaVersion). Sessions and
// jobs also have an INTEGER `seq` (their order and page token) that is not a record field.
extern const Table<RobotRecord> kRobotTable;
extern const Table<SessionRecord> kSessionTable;
extern const Table<CaptureRecord> kCaptureTable;
extern const Table<JobRecord> kJobTable;
extern const Table<ResultRecord> kResultTable;

// "a, b, c" (each name after `prefix`, e.g. "s.").
template <typename R>
std::string ColumnList(const Table<R>& table, absl::string_view prefix = "") {
  std::string out;
  for (const Column<R>& c : table.columns) {
    absl::StrAppend(&out, out.empty() ? "" : ", ", prefix, c.name);
  }
  return out;
}

// "<verb> INTO t(a, b) VALUES(?, ?)" ("INSERT", "INSERT OR REPLACE"); `with_seq` puts
// the table's `seq` first (parameter 1, the record's fields from 2).
template <typename R>
std::string InsertSql(const Table<R>& table, absl::string_view verb = "INSERT",
                      bool with_seq = false) {
  std::string marks = with_seq ? "?" : "";
  for (std::size_t i = 0; i < table.columns.size(); ++i) {
    absl::StrAppend(&marks, marks.empty() ? "?" : ", ?");
  }
  return absl::StrCat(verb, " INTO ", table.name, "(", with_seq ? "seq, " : "", ColumnList(table),
                      ") VALUES(", marks, ")");
}

// Binds every field of `record` to parameters first_param, first_param + 1, ...
template <typename R>
void BindRow(Stmt& s, const Table<R>& table, const R& record, int first_param = 1) {
  int i = first_param;
  for (const Column<R>& c : table.columns) c.bind(s, i++, record);
}

// Reads the record whose columns start at column `first_column` of the current row.
template <typename R>
absl::StatusOr<R> ReadRow(const Stmt& s, const Table<R>& table, int first_column = 0) {
  R record;
  int c = first_column;
  for (const Column<R>& col : table.columns) RETURN_IF_ERROR(col.read(s, c++, record));
  return record;
}

// Inserts `record` as the next row of `table` (sessions or jobs, whose seq is never
// reused, also after deletes: Connection::NextSeqSql): sets record.*id to `id_prefix` and the seq
// in six digits ("s-000001") and record.create_time_ms to now. Two statements (the seq, the
// insert).
template <typename R>
absl::Status InsertNumbered(Connection& db, const Table<R>& table, absl::string_view id_prefix,
                            std::string R::*id, R& record) {
  ASSIGN_OR_RETURN(Stmt next, db.Prepare(db.NextSeqSql()));
  next.Bind(1, std::string(table.name));
  RETURN_IF_ERROR(next.Step());
  const int64_t seq = next.Int(0);
  record.*id = absl::StrFormat("%s%06d", id_prefix, seq);
  record.create_time_ms = NowMs();
  ASSIGN_OR_RETURN(Stmt insert, db.Prepare(InsertSql(table, "INSERT", /*with_seq=*/true)));
  insert.Bind(1, seq);
  BindRow(insert, table, record, /*first_param=*/2);
  return insert.Run();
}

// The row readers of each listing (the SELECTs that feed them are built from the same
// tables: "seq, <columns>" for jobs; sessions add two capture counts at the end).
absl::StatusOr<SessionRecord> ReadSessionRow(const Stmt& s);  // s.seq, columns, counts, owner
absl::StatusOr<JobRecord> ReadJobRow(const Stmt& s);          // seq, columns
// "SELECT ... FROM sessions s"; the owner column (schema v4) reads as '' in older schemas.
std::string SessionSelect(int schema_version = kLatestSchemaVersion);
std::string JobSelect();  // "SELECT ... FROM jobs"
// "SELECT <the table's columns>, <markers> FROM captures": the markers column from
// kMarkersSchemaVersion on, '' before.
std::string CaptureSelect(int schema_version);
// A row of CaptureSelect.
absl::StatusOr<CaptureRecord> ReadCaptureRow(const Stmt& s);
// The markers as stored: "1:x,y,z;2:x,y,z" with exact decimals ('' for none).
std::string MarkersText(const std::vector<MarkerPointRecord>& markers);

// --- Listings ----------------------------------------------------------------------

// The cursor a listing resumes from: `first` for an empty token, else the token's value.
// InvalidArgument when page_size is not in [1, 1000] or the token is malformed.
absl::StatusOr<int64_t> PageCursor(int page_size, const std::string& page_token, int64_t first);

// Reads a page from a query that selects up to page_size + 1 rows: at most page_size
// records, and when there are more a next_page_token, the INTEGER in column `key_column`
// of the last record returned.
template <typename R, typename ReadRowFn>
absl::StatusOr<Page<R>> ReadPage(Stmt& s, int page_size, int key_column, ReadRowFn read_row) {
  Page<R> page;
  int64_t last_key = 0;
  while (true) {
    ASSIGN_OR_RETURN(const bool row, s.Step());
    if (!row) break;
    if (static_cast<int>(page.items.size()) == page_size) {
      page.next_page_token = absl::StrCat(last_key);
      break;
    }
    last_key = s.Int(key_column);
    ASSIGN_OR_RETURN(R record, read_row(s));
    page.items.push_back(std::move(record));
  }
  return page;
}

}  // namespace calib::storage

#endif  // CALIB_STORAGE_SRC_ROW_CODEC_H_
