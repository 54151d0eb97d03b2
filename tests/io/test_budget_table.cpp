// budget.csv's column table: a row read back is the record written, to the last bit, and a row
// whose change columns do not follow from its values is refused, naming the column.
#include <gtest/gtest.h>

#include "io/budget_table.hpp"
#include "io/config.hpp"
#include "io/csv.hpp"

using namespace stiffmap;

namespace {

std::vector<std::string> cells_of(const std::string& row) {
  std::vector<std::string> c;
  std::size_t a = 0;
  while (true) {
    const std::size_t b = row.find(',', a);
    c.push_back(row.substr(a, b == std::string::npos ? b : b - a));
    if (b == std::string::npos) return c;
    a = b + 1;
  }
}

}  // namespace

TEST(BudgetTable, ARowReadBackIsTheRecordWritten) {
  const io::Config config = io::Config::defaults();
  compare::BudgetEvaluator ev(io::settings(config));
  const io::BudgetTable table(compare::default_ladder());
  for (const auto& [x, y] : {std::pair{0.0, 550.0}, {-250.0, 650.0}, {0.0, 200.0}}) {
    const compare::BudgetRecord b = ev.record(x, y);
    const std::string row = table.row(b);
    const auto cells = cells_of(row);
    ASSERT_EQ(cells.size(), cells_of(table.header()).size());
    const compare::BudgetRecord r = table.read(cells, "budget.csv", 2);
    EXPECT_EQ(table.row(r), row);
    EXPECT_EQ(r.reason, b.reason);
    if (b.reason != mechanism::Reason::Reachable) continue;
    for (std::size_t k = 0; k < b.rungs.size(); ++k)
      for (int v = 0; v < 2; ++v) {
        EXPECT_EQ(r.rungs[k][v].deflection, b.rungs[k][v].deflection);
        for (int j = 0; j < 3; ++j)
          for (int i = 0; i <= j; ++i)
            EXPECT_EQ(r.rungs[k][v].compliance(i, j), b.rungs[k][v].compliance(i, j));
        EXPECT_EQ(r.rungs[k][v].certified, b.rungs[k][v].certified);
      }
  }
}

TEST(BudgetTable, AChangeCellThatDoesNotFollowIsRefusedByName) {
  const io::Config config = io::Config::defaults();
  compare::BudgetEvaluator ev(io::settings(config));
  const io::BudgetTable table(compare::default_ladder());
  auto cells = cells_of(table.row(ev.record(0, 550)));
  const auto names = cells_of(table.header());
  std::size_t k = 0;
  while (names[k] != "delta_guyan_passive_f2_rel") ++k;
  cells[k] = io::format_double(io::parse_double(cells[k]) * 1.5);
  try {
    table.read(cells, "budget.csv", 7);
    ADD_FAILURE() << "edited row read";
  } catch (const io::ReadError& e) {
    EXPECT_NE(std::string(e.what()).find("budget.csv line 7, column delta_guyan_passive_f2_rel"),
              std::string::npos)
        << e.what();
  }
}
