#pragma once
// ParaView files: VTK XML UnstructuredGrid (.vtu, ASCII) and a .pvd collection, written from
// typed data with the documented file format (no VTK library). `stiffmap point X Y --vtu DIR`
// writes, for each FE variant, the mesh at rest, under the load and in every mode (docs/export.md).
#include <Eigen/Core>
#include <string>
#include <vector>

#include "compare/evaluate.hpp"
#include "compare/settings.hpp"

namespace stiffmap::io {

// VTK cell types used here (VTK's vtkCellType.h).
inline constexpr int kVtkVertex = 1;
inline constexpr int kVtkLine = 3;
inline constexpr int kVtkPolyLine = 4;

// One data array: `components` values per tuple, Int32 when `integer`, else Float64.
struct VtuArray {
  std::string name;
  int components = 1;
  bool integer = false;
  std::vector<double> values;
};

struct VtuCell {
  int type = kVtkLine;
  std::vector<int> points;
};

// One UnstructuredGrid piece: planar points (written with z = 0), cells, point data (one tuple a
// point), cell data (one tuple a cell) and field data (any number of tuples).
struct VtuGrid {
  std::vector<Eigen::Vector2d> points;
  std::vector<VtuCell> cells;
  std::vector<VtuArray> point_data, cell_data, field_data;
};

// The .vtu text. Throws std::invalid_argument when an array's size does not match its points
// or cells, or a cell names a point that does not exist.
std::string vtu_text(const VtuGrid& grid);

// One dataset of a .pvd collection: a file (relative to the .pvd), its time step and a name.
struct PvdEntry {
  double timestep = 0;
  std::string file;
  std::string name;
};
std::string pvd_text(const std::vector<PvdEntry>& entries);

// A dataset to write: file name, name in the collection, time step, content.
struct VtuDataset {
  std::string file;
  std::string name;
  double timestep = 0;
  VtuGrid grid;
};

// The datasets of one FE variant at a pose, from its mesh and result: "<variant>_rest.vtu"
// (time step 0, zero displacement), "<variant>_load.vtu" (1, under the configured load at B)
// and "<variant>_mode_<j>.vtu" (1 + j, mode j's M-normalised shape). Every file has the same
// point arrays: "displacement" (u_x, u_y, 0) m, "rotation" (0, 0, r_z) rad, "member"
// (mesh::Member) and "link" (the paper's link number, mesh::link_of); cell arrays "member",
// "link" and "kind" (0 beam element, 1 rigid connection, 2 point mass).
std::vector<VtuDataset> fe_datasets(const compare::Settings& settings,
                                    const compare::VariantResult& fe, const mesh::Mesh& mesh,
                                    mechanism::Variant variant);

// Writes the datasets of every FE variant computed in `record` into `dir` (an existing folder),
// each file atomically, then "<variant>.pvd" listing them; removes stale
// "<variant>_mode_<j>.vtu" files of a previous run with more modes. Returns the .pvd paths.
std::vector<std::string> write_point_vtu(const std::string& dir, const compare::Settings& settings,
                                         const compare::PoseRecord& record,
                                         const compare::Evaluator& evaluator);

}  // namespace stiffmap::io
