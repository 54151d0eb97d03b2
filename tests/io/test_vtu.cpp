// The VTK XML writer of io/vtu: the text of a small grid and of a collection, and its refusal of
// arrays that do not fit (the files of `point --vtu` are read back by tests/app/vtu_readback.py).
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "io/vtu.hpp"

using namespace stiffmap;

namespace {

io::VtuGrid two_lines() {
  io::VtuGrid g;
  g.points = {{0.0, 0.0}, {0.5, 0.25}, {1.0, 0.0}};
  g.cells = {{io::kVtkLine, {0, 1}}, {io::kVtkLine, {1, 2}}, {io::kVtkVertex, {2}}};
  g.point_data = {{"displacement", 3, false, {0, 0, 0, 0.1, -2e-7, 0, 1, 0, 0}}};
  g.cell_data = {{"member", 1, true, {0, 1, 9}}};
  g.field_data = {{"frequency_hz", 1, false, {31.664099712165882}}};
  return g;
}

bool has(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

}  // namespace

TEST(Vtu, WritesPointsCellsAndArraysInTheXmlFormat) {
  const std::string t = io::vtu_text(two_lines());
  EXPECT_TRUE(has(t, "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\""));
  EXPECT_TRUE(has(t, "<Piece NumberOfPoints=\"3\" NumberOfCells=\"3\">"));
  EXPECT_TRUE(has(t, "0.5 0.25 0\n"));  // z = 0, shortest round-trip numbers
  EXPECT_TRUE(has(t, "0.1 -2e-07 0\n"));
  EXPECT_TRUE(has(t,
                  "Name=\"connectivity\" NumberOfComponents=\"1\" format=\"ascii\">\n"
                  "          0 1 1 2 2\n"));
  EXPECT_TRUE(has(t,
                  "Name=\"offsets\" NumberOfComponents=\"1\" format=\"ascii\">\n"
                  "          2 4 5\n"));
  EXPECT_TRUE(has(t,
                  "Name=\"types\" NumberOfComponents=\"1\" format=\"ascii\">\n"
                  "          3 3 1\n"));
  EXPECT_TRUE(has(t, "<DataArray type=\"Int32\" Name=\"member\""));
  EXPECT_TRUE(has(t, "Name=\"frequency_hz\" NumberOfComponents=\"1\" NumberOfTuples=\"1\""));
  EXPECT_TRUE(has(t, "31.664099712165882"));
  EXPECT_TRUE(has(t, "</VTKFile>\n"));
}

TEST(Vtu, RefusesArraysThatDoNotFitAndCellsNamingMissingPoints) {
  auto g = two_lines();
  g.point_data[0].values.pop_back();
  EXPECT_THROW(io::vtu_text(g), std::invalid_argument);
  g = two_lines();
  g.cell_data[0].values.push_back(2);
  EXPECT_THROW(io::vtu_text(g), std::invalid_argument);
  g = two_lines();
  g.cells[1].points[1] = 3;
  EXPECT_THROW(io::vtu_text(g), std::invalid_argument);
}

TEST(Vtu, CollectionListsEveryDatasetWithItsTimeStepAndEscapedName) {
  const std::string t =
      io::pvd_text({{0, "passive_rest.vtu", "passive at rest"}, {2, "m.vtu", "mode 1 <\"a\"&>"}});
  EXPECT_TRUE(has(t, "<VTKFile type=\"Collection\""));
  EXPECT_TRUE(has(t,
                  "<DataSet timestep=\"0\" part=\"0\" file=\"passive_rest.vtu\" "
                  "name=\"passive at rest\"/>"));
  EXPECT_TRUE(has(t,
                  "timestep=\"2\" part=\"0\" file=\"m.vtu\" name=\"mode 1 &lt;&quot;a&quot;"
                  "&amp;&gt;\"/>"));
}
