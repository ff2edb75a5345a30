/// @file
/// `rhomp view DIR`: (re)writes DIR/view.html, the 3D replay page of a run folder.

#include <cstdio>
#include <iostream>

#include "app/commands.hpp"
#include "view/replay_page.hpp"

namespace rhomp::app {

int runView(const ViewOptions& options) {
  const view::ReplayPageInfo info = view::writeReplayPage(options.dir);
  char timing[64];
  std::snprintf(timing, sizeof timing, "%.3f s", info.seconds);
  std::cout << info.path << "\n";
  std::cerr << "rhomp: wrote " << info.path << ": " << info.frames << " frames of " << info.steps << " steps, "
            << info.robot_parts << " robot shapes, " << info.objects << " objects"
            << (info.has_prior ? ", with the prior" : "") << ", in " << timing << "\n";
  return 0;
}

}  // namespace rhomp::app
