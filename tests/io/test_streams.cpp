// The streaming pieces of a map: the CSV line reader, the append-and-sync file and the exact
// second-pass medians.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <random>

#include "compare/errors.hpp"
#include "compare/evaluate.hpp"
#include "compare/stats.hpp"
#include "io/append_file.hpp"
#include "io/columns.hpp"
#include "io/config.hpp"
#include "io/csv_reader.hpp"
#include "io/files.hpp"
#include "io/summary.hpp"

namespace fs = std::filesystem;
using namespace stiffmap;
using namespace stiffmap::io;

namespace {

fs::path temp(const std::string& name) {
  return fs::temp_directory_path() / ("stiffmap_io_" + name + "_" + std::to_string(::getpid()));
}

}  // namespace

TEST(CsvReader, GivesCellsLineNumbersAndTheOffsetPastEachLine) {
  const auto p = temp("reader");
  write_file_atomically(p.string(), "a,b,c\n1,,3\n\n4,5,6");
  CsvReader r(p.string());
  std::vector<std::string> cells;
  ASSERT_TRUE(r.next(cells));
  EXPECT_EQ(cells, (std::vector<std::string>{"a", "b", "c"}));
  EXPECT_EQ(r.line(), 1u);
  EXPECT_EQ(r.end(), 6u);
  EXPECT_TRUE(r.terminated());
  ASSERT_TRUE(r.next(cells));
  EXPECT_EQ(cells, (std::vector<std::string>{"1", "", "3"}));
  EXPECT_EQ(r.end(), 11u);
  ASSERT_TRUE(r.next(cells));  // an empty line is one empty cell
  EXPECT_EQ(cells, (std::vector<std::string>{""}));
  ASSERT_TRUE(r.next(cells));
  EXPECT_EQ(cells, (std::vector<std::string>{"4", "5", "6"}));
  EXPECT_EQ(r.line(), 4u);
  EXPECT_EQ(r.end(), 17u);
  EXPECT_FALSE(r.terminated()) << "a last line without its newline is a torn write";
  EXPECT_FALSE(r.next(cells));
  fs::remove(p);
}

TEST(CsvReader, ReadsLinesLongerThanItsBufferAndManyLinesAcrossBufferEdges) {
  const auto p = temp("long");
  std::string text, long_cell(3'000'000, 'x');
  text += long_cell + ",y\n";
  std::mt19937 rng(7);
  std::vector<std::string> lines;
  for (int i = 0; i < 200000; ++i) {
    lines.push_back(std::to_string(rng()) + "," + std::to_string(i));
    text += lines.back() + "\n";
  }
  write_file_atomically(p.string(), text);
  CsvReader r(p.string());
  std::vector<std::string> cells;
  ASSERT_TRUE(r.next(cells));
  ASSERT_EQ(cells.size(), 2u);
  EXPECT_EQ(cells[0], long_cell);
  std::uint64_t offset = r.end();
  for (const auto& l : lines) {
    ASSERT_TRUE(r.next(cells));
    ASSERT_EQ(cells[0] + "," + cells[1], l);
    offset += l.size() + 1;
    ASSERT_EQ(r.end(), offset);
  }
  EXPECT_FALSE(r.next(cells));
  EXPECT_EQ(offset, text.size());
  fs::remove(p);
}

TEST(CsvReader, AFolderOrAMissingFileIsAReadErrorNamingIt) {
  const auto d = temp("folder");
  fs::create_directories(d);
  for (const auto& p : {d, d / "missing.csv"}) {
    try {
      CsvReader r(p.string());
      ADD_FAILURE() << "opened " << p;
    } catch (const ReadError& e) {
      EXPECT_NE(std::string(e.what()).find(p.string()), std::string::npos) << e.what();
    }
  }
  fs::remove_all(d);
}

TEST(AppendFile, TruncatesToWhatIsKeptAndAppendsAfterIt) {
  const auto p = temp("append");
  {
    AppendFile f(p.string(), true);
    f.append("header\n");
    f.append("row 1\nrow 2 torn");
    f.sync();
    EXPECT_EQ(f.size(), 23u);
  }
  EXPECT_EQ(read_file(p.string()), "header\nrow 1\nrow 2 torn");
  {
    AppendFile f(p.string(), false, 13);
    EXPECT_EQ(f.size(), 13u);
    f.append("row 2\n");
  }
  EXPECT_EQ(read_file(p.string()), "header\nrow 1\nrow 2\n");
  { AppendFile f(p.string(), true); }
  EXPECT_EQ(read_file(p.string()), "");
  fs::remove(p);
}

// The second pass gives the same medians as sorting the values in memory, whether it takes all
// columns in one pass or one column a pass; empty cells (NaN) are left out.
TEST(TimingMedians, EqualTheInMemoryMediansInOneOrManyPasses) {
  compare::Selection s;
  const TimingTable table(s);
  const std::size_t cols = table.columns().size();
  ASSERT_GT(cols, 3u);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0, 100);
  for (const std::size_t rows : {std::size_t{1}, std::size_t{2}, std::size_t{1001}}) {
    std::vector<std::vector<double>> values(cols);
    std::string text = table.header() + "\n";
    for (std::size_t r = 0; r < rows; ++r) {
      compare::PoseTiming t;
      for (std::size_t c = 0; c < cols; ++c) {
        const double v = (r % 7 == 3 && c == 1) ? std::nan("") : u(rng);
        table.columns()[c].set(t, v);
        values[c].push_back(v);
      }
      text += table.row(1.0 * r, 2.0, t) + "\n";
    }
    const auto p = temp("medians");
    write_file_atomically(p.string(), text);
    for (const std::size_t budget : {std::size_t{256} << 20, std::size_t{1}}) {
      const auto m = timing_medians(p.string(), table, rows, nullptr, budget);
      ASSERT_TRUE(m.has_value());
      for (std::size_t c = 0; c < cols; ++c) {
        const double want = compare::median(values[c]);
        const auto& got = (*m)[table.columns()[c].name + "_median"];
        ASSERT_TRUE(got.is_number()) << table.columns()[c].name;
        EXPECT_EQ(got.get<double>(), want) << table.columns()[c].name << ", " << rows << " rows";
      }
    }
    EXPECT_FALSE(timing_medians(p.string(), table, rows, [] { return true; }).has_value())
        << "a stop is honoured";
    fs::remove(p);
  }
}

// An FE result that is not certified is counted under fe_certificate and left out of the error
// statistics, whose numbers would otherwise rest on it.
TEST(MapStatistics, UncertifiedFeResultsAreCountedNotAveraged) {
  const compare::Settings st = settings(Config::defaults());
  compare::Evaluator ev(st, compare::Selection{});
  const compare::PoseRecord good = ev.record(0, 550);
  ASSERT_TRUE(good.at(compare::ModelKind::Fe, compare::Variant::Passive).certified);
  compare::PoseRecord bad = ev.record(100, 600);
  bad.at(compare::ModelKind::Fe, compare::Variant::Passive).certified = false;
  MapStatistics stats(compare::Selection{}, compare::fe_mode_columns(st), st.mech.link[5].length);
  stats.add(good);
  stats.add(bad);
  const auto j = stats.json();
  EXPECT_EQ(j["fe_certificate"]["fe_passive"]["not_certified"].get<int>(), 1);
  EXPECT_EQ(j["fe_certificate"]["fe_passive"]["certified"].get<int>(), 1);
  EXPECT_EQ(j["errors"]["err_passive_f1_rel"]["count"].get<int>(), 1);
  EXPECT_EQ(j["errors"]["err_no_passive_f1_rel"]["count"].get<int>(), 2);
  const double want = compare::frequency_error(good, compare::Variant::Passive, 0);
  EXPECT_EQ(j["errors"]["err_passive_f1_rel"]["mean"].get<double>(), want);
}
