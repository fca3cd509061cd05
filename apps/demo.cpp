// SPDX-License-Identifier: GPL-3.0-or-later
// `coseg demo`: writes a synthetic shape family with ground truth.
#include <algorithm>
#include <iostream>

#include "commands.hpp"
#include "coseg/synthetic.hpp"

namespace coseg::cli {

CLI::App* addDemoCommand(CLI::App& app, DemoArgs& a) {
  auto* demo = app.add_subcommand("demo", "write a synthetic shape family with ground truth");
  demo->add_option("-o,--out", a.out, "output folder")->capture_default_str();
  demo->add_option("--kind", a.kind, "goblet, table or animal")->capture_default_str();
  demo->add_option("-n,--shapes", a.shapes, "number of shapes")->capture_default_str()->check(CLI::Range(1, 1000));
  demo->add_option("--seed", a.seed, "seed")->capture_default_str()->transform(seedText());
  demo->add_option("--faces", a.faces, "about this many faces per shape, within 20% (0: 2,000 to 20,000)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1000000));
  demo->footer("Example:\n  coseg demo --kind animal -n 10 -o family/");
  return demo;
}

int runDemo(const DemoArgs& a, const Globals& globals) {
  SyntheticOptions so;
  so.kind = parseSyntheticKind(a.kind);
  so.shapes = a.shapes;
  so.seed = a.seed;
  if (a.faces > 0) {  // within 20% of `faces`, on even counts
    so.minFaces = std::max(500, (a.faces * 4 / 5) & ~1);
    so.maxFaces = std::max(so.minFaces + 2, (a.faces * 6 / 5) & ~1);
  }
  const auto family = syntheticFamily(so);
  writeFamily(family, a.out);
  if (!globals.chatter.quiet)
    std::cout << "coseg demo: wrote " << family.size() << " " << a.kind << " shapes (" << family.front().partNames.size()
              << " parts) to " << a.out << "\n";
  return 0;
}

}  // namespace coseg::cli
