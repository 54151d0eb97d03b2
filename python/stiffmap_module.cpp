// The Python module `stiffmap` (docs/python.md): thin bindings over the C++ API. The
// configuration is io::Config, a pose is compare::Evaluator::record reported through
// io::point_json (the document `stiffmap point --json` prints), a map is jobs::compute_map read
// through io::MapTable's columns (those of map.csv). Nothing is computed here.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "compare/evaluate.hpp"
#include "compare/grid.hpp"
#include "io/columns.hpp"
#include "io/config.hpp"
#include "io/point_report.hpp"
#include "jobs/map.hpp"
#include "jobs/runner.hpp"
#include "mechanism/reason.hpp"

namespace py = pybind11;
using namespace stiffmap;
using json = nlohmann::ordered_json;

namespace {

bool all_numbers(const json& a) {
  for (const auto& e : a)
    if (!e.is_number()) return false;
  return true;
}

bool all_integers(const json& a) {
  for (const auto& e : a)
    if (!e.is_number_integer()) return false;
  return true;
}

// A JSON value as Python: objects become dicts, arrays of numbers 1-D numpy arrays (int64 when
// every element is an integer, float64 otherwise), rectangular arrays of such arrays 2-D float64
// arrays, other arrays lists. Doubles are passed as they are: no text in between.
py::object to_python(const json& j) {
  switch (j.type()) {
    case json::value_t::object: {
      py::dict d;
      for (const auto& [k, v] : j.items()) d[py::str(k)] = to_python(v);
      return d;
    }
    case json::value_t::array: {
      if (all_numbers(j)) {
        if (!j.empty() && all_integers(j)) {
          py::array_t<std::int64_t> a(static_cast<py::ssize_t>(j.size()));
          auto m = a.mutable_unchecked<1>();
          for (std::size_t i = 0; i < j.size(); ++i) m(i) = j[i].get<std::int64_t>();
          return a;
        }
        py::array_t<double> a(static_cast<py::ssize_t>(j.size()));
        auto m = a.mutable_unchecked<1>();
        for (std::size_t i = 0; i < j.size(); ++i) m(i) = j[i].get<double>();
        return a;
      }
      bool matrix = true;
      for (const auto& row : j)
        matrix = matrix && row.is_array() && row.size() == j[0].size() && all_numbers(row);
      if (matrix) {
        py::array_t<double> a(
            {static_cast<py::ssize_t>(j.size()), static_cast<py::ssize_t>(j[0].size())});
        auto m = a.mutable_unchecked<2>();
        for (std::size_t r = 0; r < j.size(); ++r)
          for (std::size_t c = 0; c < j[r].size(); ++c) m(r, c) = j[r][c].get<double>();
        return a;
      }
      py::list l;
      for (const auto& e : j) l.append(to_python(e));
      return l;
    }
    case json::value_t::string:
      return py::str(j.get<std::string>());
    case json::value_t::boolean:
      return py::bool_(j.get<bool>());
    case json::value_t::number_integer:
      return py::int_(j.get<std::int64_t>());
    case json::value_t::number_unsigned:
      return py::int_(j.get<std::uint64_t>());
    case json::value_t::number_float:
      return py::float_(j.get<double>());
    default:
      return py::none();
  }
}

py::object value_to_python(const io::Value& v) {
  if (const auto* d = std::get_if<double>(&v)) return py::float_(*d);
  if (const auto* i = std::get_if<std::int64_t>(&v)) return py::int_(*i);
  return py::str(std::get<std::string>(v));
}

// A Python value as the text `--set KEY=VALUE` would carry: floats in Python's shortest
// round-trip form, so that the double is the one given.
std::string value_text(const py::handle& value) {
  if (py::isinstance<py::bool_>(value))
    throw py::type_error("a configuration value is a number or a string, not a bool");
  if (py::isinstance<py::str>(value)) return value.cast<std::string>();
  if (py::isinstance<py::int_>(value) || py::isinstance<py::float_>(value))
    return py::repr(value).cast<std::string>();
  throw py::type_error("a configuration value is a number or a string, not " +
                       py::repr(py::type::handle_of(value)).cast<std::string>());
}

compare::Settings settings_of(const io::Config& config) {
  try {
    return io::settings(config);
  } catch (const io::ConfigError& e) {
    throw py::value_error(e.what());
  }
}

compare::Selection selection_of(const std::string& model, const std::string& variant,
                                bool fe_error) {
  compare::Selection s;
  if (model == "lumped")
    s.fe = false;
  else if (model == "fe")
    s.lumped = false;
  else if (model != "both")
    throw py::value_error("model=\"" + model + "\" is not one of \"lumped\", \"fe\", \"both\"");
  if (variant == "passive")
    s.no_passive = false;
  else if (variant == "no_passive")
    s.passive = false;
  else if (variant != "both")
    throw py::value_error("variant=\"" + variant +
                          "\" is not one of \"passive\", \"no_passive\", \"both\"");
  s.fe_error = s.fe && fe_error;
  return s;
}

// region_mm: (xmin, xmax, ymin, ymax) or "XMIN:XMAX,YMIN:YMAX", in mm as the CLI's --region.
std::string region_text(const py::handle& region) {
  if (py::isinstance<py::str>(region)) return region.cast<std::string>();
  const auto r = region.cast<std::vector<double>>();
  if (r.size() != 4)
    throw py::value_error(
        "region_mm: expected (xmin, xmax, ymin, ymax) or \"XMIN:XMAX,YMIN:YMAX\"");
  const auto t = [](double v) { return py::repr(py::float_(v)).cast<std::string>(); };
  return t(r[0]) + ":" + t(r[1]) + "," + t(r[2]) + ":" + t(r[3]);
}

py::dict point(double x_m, double y_m, const io::Config& config) {
  if (!std::isfinite(x_m) || !std::isfinite(y_m))
    throw py::value_error("the pose must be two finite numbers in m");
  const compare::Settings settings = settings_of(config);
  compare::PoseRecord r;
  json j;
  {
    py::gil_scoped_release release;
    compare::Evaluator evaluator(settings, compare::Selection{});
    const double x_mm = x_m * 1e3;
    evaluator.record_batch(&x_mm, y_m * 1e3, 1, &r);  // as the pose's row in a map, bit for bit
    j = io::point_json(settings, r);
  }
  py::dict d = to_python(j);
  if (r.reason != mechanism::Reason::Reachable) {
    d["reason"] = std::string(mechanism::to_key(r.reason));
    d["reason_text"] = std::string(mechanism::to_string(r.reason));
    return d;
  }
  d["reason"] = std::string(mechanism::to_key(r.reason));
  const auto& p = r.joints.points;
  py::dict points;
  const std::pair<const char*, const mechanism::Vec2*> named[] = {
      {"O1", &p.O1}, {"O2", &p.O2}, {"A1", &p.A1}, {"A2", &p.A2}, {"B", &p.B},   {"B1", &p.B1},
      {"B2", &p.B2}, {"P7", &p.P7}, {"P8", &p.P8}, {"C7", &p.C7}, {"C8", &p.C8}, {"C6", &p.C6}};
  for (const auto& [n, v] : named) {
    py::array_t<double> a(2);
    a.mutable_at(0) = v->x();
    a.mutable_at(1) = v->y();
    points[n] = a;
  }
  d["joints"]["points_m"] = points;
  d["fe_certified"] = io::fe_certified(r);
  return d;
}

py::object map(const io::Config& config, const py::object& region_mm, double step_mm,
               const std::string& grid, int threads, const std::string& model,
               const std::string& variant, bool fe_error, const py::object& dataframe) {
  const compare::Settings settings = settings_of(config);
  const compare::Selection selection = selection_of(model, variant, fe_error);
  compare::Grid g;
  try {
    g = compare::make_grid(region_mm.is_none() ? "-250:250,450:650" : region_text(region_mm),
                           step_mm, grid);
    jobs::threads_for(threads);
  } catch (const std::invalid_argument& e) {
    throw py::value_error(e.what());
  }
  compare::MapResult result;
  {
    py::gil_scoped_release release;
    result = jobs::compute_map(settings, selection, g, threads);
  }
  // Only SIGINT/SIGTERM stop a run (the runner's handler holds them while it computes).
  for (char done : result.line_done)
    if (!done) {
      PyErr_SetNone(PyExc_KeyboardInterrupt);
      throw py::error_already_set();
    }
  const io::MapTable table(selection, compare::fe_mode_columns(settings), result.error_length());
  py::dict columns;
  const std::size_t n = result.poses.size();
  for (const auto& c : table.columns()) {
    if (c.text) {
      py::list l;
      for (const auto& p : result.poses) l.append(c.text(p));
      columns[py::str(c.name)] = py::array(l);
    } else {
      py::array_t<double> a(static_cast<py::ssize_t>(n));
      auto m = a.mutable_unchecked<1>();
      for (std::size_t k = 0; k < n; ++k) m(k) = c.get(result.poses[k]);
      columns[py::str(c.name)] = a;
    }
  }
  bool as_frame = false;
  py::object pandas;
  if (dataframe.is_none()) {
    try {
      pandas = py::module_::import("pandas");
      as_frame = true;
    } catch (const py::error_already_set&) {
    }
  } else if (dataframe.cast<bool>()) {
    pandas = py::module_::import("pandas");
    as_frame = true;
  }
  if (as_frame) return pandas.attr("DataFrame")(columns);
  return columns;
}

}  // namespace

PYBIND11_MODULE(_stiffmap, m) {
  m.doc() =
      "stiffmap: stiffness and natural frequencies of the 2RSS+PPaP manipulator, lumped "
      "model and beam FE reference (docs/python.md)";

  py::class_<io::Config>(m, "Config",
                         "The configuration: the built-in defaults (Table 1 plus MODEL.md's "
                         "assumed values), overridden from a TOML file and by key.")
      .def(py::init([] { return io::Config::defaults(); }), "The built-in defaults.")
      .def_static(
          "load",
          [](const std::string& path) {
            io::Config c = io::Config::defaults();
            try {
              c.load_file(path);
            } catch (const io::ConfigError& e) {
              throw py::value_error(e.what());
            }
            return c;
          },
          py::arg("path"), "The defaults overridden by a TOML file (as --config FILE).")
      .def(
          "set",
          [](io::Config& c, const std::string& key, const py::object& value) -> io::Config& {
            try {
              // Checks the key and the value; what single keys cannot (a geometry that closes
              // nowhere) is checked by point() and map(), as the CLI does before it runs.
              c.set(key, value_text(value));
            } catch (const io::ConfigError& e) {
              throw py::value_error(e.what());
            }
            return c;
          },
          py::arg("key"), py::arg("value"), py::return_value_policy::reference_internal,
          "Sets one key (as --set KEY=VALUE); raises ValueError with the CLI's message.")
      .def(
          "get",
          [](const io::Config& c, const std::string& key) {
            try {
              return value_to_python(c.get(key));
            } catch (const std::out_of_range& e) {
              throw py::key_error(e.what());
            }
          },
          py::arg("key"))
      .def("toml", &io::Config::to_toml, "The full configuration as TOML (as `stiffmap config`).")
      .def_static("keys", &io::Config::keys)
      .def("__eq__", [](const io::Config& a, const io::Config& b) { return a == b; })
      .def("__copy__", [](const io::Config& c) { return c; })
      .def("__deepcopy__", [](const io::Config& c, py::dict) { return c; });

  m.def("point", &point, py::arg("x_m"), py::arg("y_m"), py::arg("config") = io::Config::defaults(),
        "One pose (B at (x_m, y_m), theta_B = 0): the document of `stiffmap point --json` as a "
        "dict, numbers as numpy arrays, SI units; reachable False and the reason's key when the "
        "pose is outside the workspace.");
  m.def("map", &map, py::arg("config") = io::Config::defaults(), py::arg("region_mm") = py::none(),
        py::arg("step_mm") = 25.0, py::arg("grid") = "", py::arg("threads") = 0,
        py::arg("model") = "both", py::arg("variant") = "both", py::arg("fe_error") = true,
        py::arg("dataframe") = py::none(),
        "A map in memory: map.csv's columns as numpy arrays (a pandas DataFrame when pandas is "
        "importable, or dataframe=True; dataframe=False for the dict); no files written.");
}
