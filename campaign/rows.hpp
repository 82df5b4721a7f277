#pragma once
// Printing query results: an aligned table for people, CSV (RFC 4180, shortest round-trip
// numbers) and JSON (an array of objects) for programs. CSV and JSON stream row by row.
#include <cstdio>
#include <string>

#include "campaign/store/sqlite.hpp"

namespace lpbf::campaign {

enum class RowFormat { Table, Csv, Json };
RowFormat parse_row_format(const std::string& s);  // throws lpbf::Error naming the choices

// Steps `s` to the end, printing every row; returns the number of rows.
long print_rows(Stmt& s, RowFormat f, std::FILE* out);

}  // namespace lpbf::campaign
