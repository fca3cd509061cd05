// SPDX-License-Identifier: GPL-3.0-or-later
// `coseg render`: renders a mesh coloured by its labels to PNG.
#include <iostream>

#include "commands.hpp"
#include "coseg/labels.hpp"
#include "coseg/render.hpp"

namespace coseg::cli {

CLI::App* addRenderCommand(CLI::App& app, RenderArgs& a) {
  auto* render = app.add_subcommand("render", "render a mesh coloured by its labels to PNG");
  render->add_option("mesh", a.mesh, "mesh file")->required();
  render->add_option("seg", a.seg, ".seg file (0-based, one label per face)")->required();
  render->add_option("-o,--out", a.out, "PNG file")->required();
  render->footer("Example:\n  coseg render mesh.off out/mesh.seg -o mesh.png");
  return render;
}

int runRender(const RenderArgs& a, const Globals& globals) {
  const Mesh mesh = loadMesh(a.mesh);
  const FaceLabels labels = readLabels(a.seg, LabelFormat::Psb, mesh.inputFaceCount);
  writePng(renderLabeledMesh(mesh, toTriangles(mesh, labels.label), RenderOptions{}), a.out);
  if (!globals.chatter.quiet) std::cout << "coseg render: wrote " << a.out << "\n";
  return 0;
}

}  // namespace coseg::cli
