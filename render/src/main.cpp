// grancyl-render: pictures of the drum from H5MD snapshot files (docs/render.md).
#include "grancyl/render/cli.hpp"

int main(int argc, char** argv) {
  return grancyl::render::render_main(argc, argv);
}
