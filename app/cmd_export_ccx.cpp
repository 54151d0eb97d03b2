#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <stdexcept>

#include "app/commands.hpp"
#include "io/calculix.hpp"
#include "io/files.hpp"

namespace stiffmap::app {

int run_export_ccx(const io::Config&, const compare::Settings& settings,
                   const ExportCcxArgs& args) {
  const auto bad = [](const std::string& what) {
    std::cerr << "stiffmap export-ccx: error: " << what << "\n";
    return kExitBadInput;
  };
  if (!std::isfinite(args.x_mm) || !std::isfinite(args.y_mm))
    return bad("the pose must be two finite numbers in mm");
  mechanism::Variant variant;
  if (args.variant == "passive")
    variant = mechanism::Variant::Passive;
  else if (args.variant == "no_passive")
    variant = mechanism::Variant::NoPassive;
  else
    return bad("--variant " + args.variant + " is not a variant: expected passive or no_passive");
  if (args.modes < 1)
    return bad("--modes " + std::to_string(args.modes) + ": expected an integer >= 1");
  if (args.out.empty())
    return bad("--out is required: the .inp file to write, e.g. --out pose.inp");
  const std::filesystem::path out(args.out);
  if (out.extension() != ".inp")
    return bad("--out " + args.out + ": ccx reads decks named *.inp; give a name ending in .inp");
  std::error_code ec;
  if (std::filesystem::is_directory(out, ec))
    return bad("--out " + args.out + " is a folder: give a file name ending in .inp");
  try {
    io::check_file_creatable(args.out, "--out");
  } catch (const std::invalid_argument& e) {
    return bad(e.what());
  }

  io::CalculixOptions options;
  options.modes = args.modes;
  options.unit_loads = !args.no_unit_loads;
  char heading[160];
  std::snprintf(heading, sizeof heading,
                "stiffmap FE model at (%g, %g) mm, variant %s, %d elements a link", args.x_mm,
                args.y_mm, mechanism::name(variant), settings.fe.elements_per_link);
  options.heading = heading;
  io::CalculixExport e;
  try {
    e = io::calculix_deck_at(settings, args.x_mm, args.y_mm, variant, options);
  } catch (const std::invalid_argument& err) {
    return bad(err.what());
  }
  if (e.reason != mechanism::Reason::Reachable) {
    std::cerr << "stiffmap export-ccx: error: (" << args.x_mm << ", " << args.y_mm
              << ") mm is outside the workspace: " << mechanism::to_string(e.reason)
              << " (nothing written)\n";
    return kExitUnreachable;
  }
  io::write_file_atomically(args.out, e.deck.text);
  std::cout << "stiffmap export-ccx: wrote " << args.out << " (B = node " << e.deck.node_B;
  if (e.deck.node_rotation > 0)
    std::cout << ", its rotation = DOF 1 of node " << e.deck.node_rotation;
  std::cout << "; " << e.deck.static_steps << " static steps, then " << e.deck.modes
            << " modes); run: ccx -i " << out.stem().string() << "\n";
  return kExitOk;
}

}  // namespace stiffmap::app
