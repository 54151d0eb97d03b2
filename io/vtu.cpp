#include "io/vtu.hpp"

#include <charconv>
#include <cmath>
#include <filesystem>
#include <regex>
#include <set>
#include <stdexcept>

#include "io/files.hpp"
#include "mesh/model.hpp"

namespace stiffmap::io {
namespace {

// Shortest text that reads back to the same double (what the JSON report writes too).
void put_number(std::string& s, double v, bool integer) {
  char buf[32];
  if (integer) {
    const auto r = std::to_chars(buf, buf + sizeof buf, static_cast<long long>(std::llround(v)));
    s.append(buf, r.ptr);
    return;
  }
  if (!std::isfinite(v)) v = 0;  // VTK's ASCII reader takes no nan/inf; none is expected here
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  s.append(buf, r.ptr);
}

std::string escaped(const std::string& t) {
  std::string s;
  for (char c : t) {
    switch (c) {
      case '&':
        s += "&amp;";
        break;
      case '<':
        s += "&lt;";
        break;
      case '>':
        s += "&gt;";
        break;
      case '"':
        s += "&quot;";
        break;
      default:
        s += c;
    }
  }
  return s;
}

void put_values(std::string& s, const std::vector<double>& values, bool integer, int per_line,
                const std::string& indent) {
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i % per_line == 0) {
      s += '\n';
      s += indent;
      s += "  ";
    } else {
      s += ' ';
    }
    put_number(s, values[i], integer);
  }
  s += '\n';
  s += indent;
}

// A DataArray element at `indent`, its values `components` a line (12 a line for scalars).
void put_array(std::string& s, const VtuArray& a, const char* extra = "",
               const std::string& indent = "        ") {
  s += indent;
  s += "<DataArray type=\"";
  s += a.integer ? "Int32" : "Float64";
  s += "\" Name=\"" + escaped(a.name) + "\" NumberOfComponents=\"" + std::to_string(a.components) +
       "\"" + extra + " format=\"ascii\">";
  put_values(s, a.values, a.integer, a.components == 1 ? 12 : a.components, indent);
  s += "</DataArray>\n";
}

void check_array(const VtuArray& a, std::size_t tuples, const char* where) {
  if (a.components < 1 || a.values.size() != tuples * static_cast<std::size_t>(a.components))
    throw std::invalid_argument(std::string("vtu: ") + where + " array \"" + a.name + "\" has " +
                                std::to_string(a.values.size()) + " values for " +
                                std::to_string(tuples) + " tuples of " +
                                std::to_string(a.components));
}

VtuArray vectors(const std::string& name, int points) {
  return {name, 3, false, std::vector<double>(3 * static_cast<std::size_t>(points), 0.0)};
}

}  // namespace

std::string vtu_text(const VtuGrid& g) {
  const std::size_t np = g.points.size(), nc = g.cells.size();
  for (const auto& a : g.point_data) check_array(a, np, "point");
  for (const auto& a : g.cell_data) check_array(a, nc, "cell");
  for (const auto& c : g.cells)
    for (int p : c.points)
      if (p < 0 || static_cast<std::size_t>(p) >= np)
        throw std::invalid_argument("vtu: a cell names point " + std::to_string(p) + " of " +
                                    std::to_string(np));
  std::string s;
  s.reserve(256 + 64 * np + 32 * nc);
  s += "<?xml version=\"1.0\"?>\n";
  s += "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" "
       "header_type=\"UInt64\">\n";
  s += "  <UnstructuredGrid>\n";
  if (!g.field_data.empty()) {
    s += "    <FieldData>\n";
    for (const auto& a : g.field_data) {
      if (a.components < 1 || a.values.size() % a.components != 0)
        throw std::invalid_argument("vtu: field array \"" + a.name + "\" is not whole tuples");
      const std::string tuples =
          " NumberOfTuples=\"" + std::to_string(a.values.size() / a.components) + "\"";
      put_array(s, a, tuples.c_str(), "      ");
    }
    s += "    </FieldData>\n";
  }
  s += "    <Piece NumberOfPoints=\"" + std::to_string(np) + "\" NumberOfCells=\"" +
       std::to_string(nc) + "\">\n";
  s += "      <PointData>\n";
  for (const auto& a : g.point_data) put_array(s, a);
  s += "      </PointData>\n      <CellData>\n";
  for (const auto& a : g.cell_data) put_array(s, a);
  s += "      </CellData>\n      <Points>\n";
  VtuArray xyz{"Points", 3, false, {}};
  xyz.values.reserve(3 * np);
  for (const auto& p : g.points) xyz.values.insert(xyz.values.end(), {p.x(), p.y(), 0.0});
  put_array(s, xyz);
  s += "      </Points>\n      <Cells>\n";
  VtuArray connectivity{"connectivity", 1, true, {}}, offsets{"offsets", 1, true, {}},
      types{"types", 1, true, {}};
  int end = 0;
  for (const auto& c : g.cells) {
    for (int p : c.points) connectivity.values.push_back(p);
    end += static_cast<int>(c.points.size());
    offsets.values.push_back(end);
    types.values.push_back(c.type);
  }
  put_array(s, connectivity);
  put_array(s, offsets);
  put_array(s, types);
  s += "      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n";
  return s;
}

std::string pvd_text(const std::vector<PvdEntry>& entries) {
  std::string s = "<?xml version=\"1.0\"?>\n";
  s += "<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\">\n";
  s += "  <Collection>\n";
  for (const auto& e : entries) {
    s += "    <DataSet timestep=\"";
    put_number(s, e.timestep, false);
    s += "\" part=\"0\" file=\"" + escaped(e.file) + "\" name=\"" + escaped(e.name) + "\"/>\n";
  }
  s += "  </Collection>\n</VTKFile>\n";
  return s;
}

std::vector<VtuDataset> fe_datasets(const compare::Settings& settings,
                                    const compare::VariantResult& fe, const mesh::Mesh& mesh,
                                    mechanism::Variant variant) {
  const fem::Model& f = mesh.fem_model();
  const int np = f.num_nodes();
  const std::string vname = mechanism::name(variant);

  // The geometry and the part ids, shared by every dataset of the variant.
  VtuGrid base;
  for (const auto& n : f.nodes()) base.points.emplace_back(n.x, n.y);
  VtuArray cell_member{"member", 1, true, {}}, cell_link{"link", 1, true, {}},
      cell_kind{"kind", 1, true, {}};
  std::vector<int> node_member(np, -1);
  const auto add_cell = [&](int type, std::vector<int> points, mesh::Member m, int kind) {
    for (int p : points)
      if (node_member[p] < 0) node_member[p] = static_cast<int>(m);
    base.cells.push_back({type, std::move(points)});
    cell_member.values.push_back(static_cast<int>(m));
    cell_link.values.push_back(mesh::link_of(m));
    cell_kind.values.push_back(kind);
  };
  for (int e = 0; e < static_cast<int>(f.beams().size()); ++e)
    add_cell(kVtkLine, {f.beams()[e].n1, f.beams()[e].n2}, mesh.element_member(e), 0);
  // Rigid connections (the rigid platform B -> B1, B2; a rigid cursor B -> C6), one line each:
  // a slave at C6 is the cursor's, the others the platform's.
  const bool has_coupler =
      variant == mechanism::Variant::Passive && mesh.last_node(mesh::Member::Coupler7) >= 0;
  for (const auto& rb : f.rigid_bodies())
    for (int s : rb.slaves) {
      bool cursor = false;
      if (has_coupler) {
        const auto& c6 = f.nodes()[mesh.last_node(mesh::Member::Coupler7)];
        cursor = f.nodes()[s].x == c6.x && f.nodes()[s].y == c6.y;
      }
      add_cell(kVtkLine, {rb.master, s}, cursor ? mesh::Member::Cursor : mesh::Member::Platform, 1);
    }
  for (const auto& pm : f.point_masses())
    add_cell(kVtkVertex, {pm.node}, mesh::Member::Platform, 2);
  base.cell_data = {cell_member, cell_link, cell_kind};
  VtuArray point_member{"member", 1, true, {}}, point_link{"link", 1, true, {}};
  for (int m : node_member) {
    point_member.values.push_back(m);
    point_link.values.push_back(m < 0 ? -1 : mesh::link_of(static_cast<mesh::Member>(m)));
  }
  const VtuArray pose{
      "pose_m", 3, false, {base.points[mesh.node_B()].x(), base.points[mesh.node_B()].y(), 0.0}};
  const VtuArray certified{"certified", 1, true, {fe.certified ? 1.0 : 0.0}};

  // One dataset from full-DOF nodal values (3 a node: u_x, u_y, r_z).
  const auto dataset = [&](std::string file, std::string name, double step,
                           const Eigen::VectorXd* q, std::vector<VtuArray> fields) {
    VtuDataset d{std::move(file), std::move(name), step, base};
    VtuArray u = vectors("displacement", np), r = vectors("rotation", np);
    if (q)
      for (int i = 0; i < np; ++i) {
        u.values[3 * i] = (*q)(3 * i);
        u.values[3 * i + 1] = (*q)(3 * i + 1);
        r.values[3 * i + 2] = (*q)(3 * i + 2);
      }
    d.grid.point_data = {u, r, point_member, point_link};
    d.grid.field_data = {pose, certified};
    for (auto& a : fields) d.grid.field_data.push_back(std::move(a));
    return d;
  };

  std::vector<VtuDataset> out;
  out.push_back(dataset(vname + "_rest.vtu", vname + " at rest", 0, nullptr, {}));
  const Eigen::MatrixXd& U = mesh.unit_displacements();
  const Eigen::Vector3d load(settings.mech.load_fx, settings.mech.load_fy, settings.mech.load_mz);
  const int cases = static_cast<int>(std::min<Eigen::Index>(U.cols(), 3));
  if (U.rows() == 3 * np && cases > 0) {
    const Eigen::VectorXd q = U.leftCols(cases) * load.head(cases);
    VtuArray l{"load_N_Nm", 3, false, {load(0), load(1), cases == 3 ? load(2) : 0.0}};
    out.push_back(dataset(vname + "_load.vtu", vname + " under the load", 1, &q, {l}));
  }
  const Eigen::MatrixXd& Phi = mesh.mode_shapes();
  const int k = std::min<int>(static_cast<int>(Phi.cols()), fe.frequencies_hz.size());
  for (int j = 0; j < k && Phi.rows() == 3 * np; ++j) {
    const Eigen::VectorXd q = Phi.col(j);
    char name[64];
    std::snprintf(name, sizeof name, "%s mode %d (%.2f Hz)", vname.c_str(), j + 1,
                  fe.frequencies_hz[j]);
    out.push_back(dataset(vname + "_mode_" + std::to_string(j + 1) + ".vtu", name, 1 + j + 1, &q,
                          {VtuArray{"mode", 1, true, {double(j + 1)}},
                           VtuArray{"frequency_hz", 1, false, {fe.frequencies_hz[j]}}}));
  }
  return out;
}

std::vector<std::string> write_point_vtu(const std::string& dir, const compare::Settings& settings,
                                         const compare::PoseRecord& record,
                                         const compare::Evaluator& evaluator) {
  namespace fs = std::filesystem;
  struct Planned {
    std::string pvd;
    std::vector<std::pair<std::string, std::string>> files;  // name, text
    std::vector<PvdEntry> entries;
    mechanism::Variant variant;
  };
  // Every text first, then the files: a failure while building writes nothing.
  std::vector<Planned> plans;
  for (mechanism::Variant v : compare::kVariants) {
    const compare::VariantResult& fe = record.at(compare::ModelKind::Fe, v);
    const mesh::Mesh* mesh = evaluator.fe_mesh(v);
    if (!fe.computed || !mesh) continue;
    Planned p{std::string(mechanism::name(v)) + ".pvd", {}, {}, v};
    for (auto& d : fe_datasets(settings, fe, *mesh, v)) {
      p.entries.push_back({d.timestep, d.file, d.name});
      p.files.emplace_back(d.file, vtu_text(d.grid));
    }
    plans.push_back(std::move(p));
  }
  std::vector<std::string> written;
  for (const auto& p : plans) {
    std::set<std::string> names;
    for (const auto& [name, text] : p.files) {
      write_file_atomically((fs::path(dir) / name).string(), text);
      names.insert(name);
    }
    write_file_atomically((fs::path(dir) / p.pvd).string(), pvd_text(p.entries));
    written.push_back((fs::path(dir) / p.pvd).string());
    // A previous run's extra modes would otherwise sit beside a collection that omits them.
    const std::regex stale(std::string(mechanism::name(p.variant)) + "_mode_[0-9]+\\.vtu");
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir, ec)) {
      const std::string n = e.path().filename().string();
      if (std::regex_match(n, stale) && !names.count(n)) fs::remove(e.path(), ec);
    }
  }
  return written;
}

}  // namespace stiffmap::io
