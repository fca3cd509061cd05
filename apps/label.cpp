// SPDX-License-Identifier: GPL-3.0-or-later
// `coseg label`: the labeling page, served on 127.0.0.1 (src/label).
#include <iostream>

#include <fmt/format.h>

#include "commands.hpp"
#include "label/server.hpp"

namespace coseg::cli {

CLI::App* addLabelCommand(CLI::App& app, LabelArgs& a) {
  auto* label = app.add_subcommand("label", "paint parts on a family in the browser and co-segment it from them");
  label->add_option("family", a.family, "a folder of meshes (or one mesh file), as coseg run reads it")->required();
  label->add_option("-o,--out", a.out, "folder of the strokes (OUT/strokes) and of the runs' outputs")
      ->capture_default_str();
  label->add_option("--port", a.port, "port on 127.0.0.1 (0: a free one)")->capture_default_str()->check(CLI::Range(0, 65535));
  a.options.descriptorCache = defaultDescriptorCacheDir();
  addMethodOptions(label, a.options);
  label->add_flag("--report", a.report, "each run also writes report.html (with PNG renders)");
  label->footer("The page's URL is printed, with its secret token; open it in a browser on this machine.\n"
                "Ctrl+C stops the server. The strokes are kept in OUT/strokes as <id>_labels.txt, which\n"
                "`coseg run DIR --labeled OUT/strokes` reads (docs/label.md).\n\n"
                "Example:\n  coseg label chairs/ -o chairs-out/");
  return label;
}

int runLabel(const LabelArgs& a, const Globals& globals) {
  LabelServerOptions o;
  o.family = a.family;
  o.out = a.out;
  o.port = a.port;
  o.run = a.options;
  checkCacheFolder(o.run.descriptorCache);
  o.report = a.report;
  o.onListening = [](const std::string& url) { std::cout << "coseg label: " << url << std::endl; };
  const bool quiet = globals.chatter.quiet;
  o.onMessage = [quiet](const std::string& line) {
    if (!quiet || line.find("warning") != std::string::npos || line.find("failed") != std::string::npos)
      std::cerr << line << std::endl;
  };
  catchInterrupts();
  serveLabelPage(o, gCancel);
  if (!quiet) std::cerr << "coseg label: stopped\n";
  return 0;
}

}  // namespace coseg::cli
