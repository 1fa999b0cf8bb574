// io::NumericTable: the CSV text of each kind of column, a table larger than its memory share
// read back and written exactly, rows handed over as they were appended.
#include "io/numeric_table.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "io/file.h"
#include "io/text.h"
#include "tests/test_util.h"

namespace pulsevs::io {
namespace {

using Kind = NumericTable::Kind;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string Written(NumericTable* t, const std::string& name) {
  const std::string p = (test::TempDir("numeric_table_test") / name).string();
  AtomicFile f(p);
  t->WriteCsv(&f);
  f.Commit();
  return ReadRegularFile(p);
}

TEST(NumericTable, WritesEachKindOfColumnAsItsText) {
  NumericTable t(
      {{"t"}, {"frame", Kind::kInteger}, {"status", Kind::kName, {"ok", "lost, badly"}}, {"x"}});
  t.AppendRow({0.1, 1e6, 1.0, -2.5e-7});
  t.AppendRow({2.0, 3.0, -1.0, kNaN});  // no name, no value: empty cells
  t.AppendRow({1.0 / 3.0, 12.0, 0.0, std::numeric_limits<double>::infinity()});
  EXPECT_EQ(Written(&t, "kinds.csv"),
            "t,frame,status,x\n"
            "0.1,1000000,\"lost, badly\",-2.5e-07\n"
            "2,3,,\n"
            "0.3333333333333333,12,ok,\n");
  EXPECT_EQ(t.rows(), 3u);
}

// 40 000 rows of 7 cells (2.2 MB, twice the memory share): the rows come back in order,
// bit for bit, whether read as numbers or as text, and reading leaves the table as it was.
TEST(NumericTable, KeepsRowsOfAnyLengthAndHandsThemOverExactly) {
  NumericTable t({{"a"}, {"b"}, {"c"}, {"d"}, {"e"}, {"f"}, {"g", Kind::kInteger}});
  std::vector<double> all;
  std::string csv = "a,b,c,d,e,f,g\n";
  for (int i = 0; i < 40000; ++i) {
    std::vector<double> row;
    for (int k = 0; k < 6; ++k) row.push_back(std::sin(i * 7.0 + k) * std::pow(10.0, k - 3));
    row.push_back(i);
    t.AppendRow(row);
    all.insert(all.end(), row.begin(), row.end());
    for (int k = 0; k < 6; ++k) csv += Num(row[k]) + ",";
    csv += std::to_string(i) + "\n";
  }
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<double> back;
    t.ForEachRow([&](const double* cells) { back.insert(back.end(), cells, cells + 7); });
    ASSERT_EQ(back.size(), all.size());
    for (std::size_t i = 0; i < all.size(); ++i) {
      ASSERT_EQ(std::memcmp(&back[i], &all[i], sizeof(double)), 0) << i;
    }
    EXPECT_EQ(Written(&t, "long.csv"), csv) << pass;
  }
}

}  // namespace
}  // namespace pulsevs::io
