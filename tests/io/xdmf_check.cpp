// Reads make_samples' snap.h5md.xmf with the XDMF library (Xdmf3, as ParaView's Xdmf3 readers
// do) and checks every frame against the known content (sample_data.hpp). Exit 0 when all agree.
#include <XdmfAttribute.hpp>
#include <XdmfDomain.hpp>
#include <XdmfGeometry.hpp>
#include <XdmfGridCollection.hpp>
#include <XdmfReader.hpp>
#include <XdmfTime.hpp>
#include <XdmfTopology.hpp>
#include <XdmfTopologyType.hpp>
#include <XdmfUnstructuredGrid.hpp>
#include <cmath>
#include <cstdio>
#include <string>

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: %s FILE.xmf PARTICLES FRAMES\n", argv[0]);
    return 2;
  }
  const unsigned n = static_cast<unsigned>(std::stoul(argv[2]));
  const unsigned frames = static_cast<unsigned>(std::stoul(argv[3]));
  int bad = 0;
  auto check = [&bad](bool ok, const std::string& what) {
    if (!ok) {
      ++bad;
      std::printf("FAIL: %s\n", what.c_str());
    }
  };
  try {
    auto domain = shared_dynamic_cast<XdmfDomain>(XdmfReader::New()->read(argv[1]));
    auto frames_in_file = domain->getGridCollection(0);
    check(frames_in_file->getNumberUnstructuredGrids() == frames, "one grid per frame");
    for (unsigned f = 0; f < frames_in_file->getNumberUnstructuredGrids(); ++f) {
      auto grid = frames_in_file->getUnstructuredGrid(f);
      const std::string at = " (frame " + std::to_string(f) + ")";
      check(std::abs(grid->getTime()->getValue() - 0.5 * (f + 1)) < 1e-12, "time" + at);
      auto topo = grid->getTopology();
      topo->read();
      check(topo->getType()->getName() == "Polyvertex", "Polyvertex topology" + at);
      check(topo->getNumberElements() == n, "one vertex per particle" + at);
      auto geo = grid->getGeometry();
      geo->read();
      check(geo->getNumberPoints() == n, "point count" + at);
      for (unsigned r = 0; r < n && geo->getSize() == 3 * n; ++r) {
        const float want[3] = {static_cast<float>(0.01 * r + f), static_cast<float>(-0.02 * r),
                               static_cast<float>(0.1 * r + 0.5 * f)};
        for (unsigned c = 0; c < 3; ++c) {
          check(geo->getValue<float>(3 * r + c) == want[c],
                "position of id " + std::to_string(r) + at);
        }
      }
      auto species = grid->getAttribute("species");
      auto diameter = grid->getAttribute("diameter");
      auto velocity = grid->getAttribute("velocity");
      check(species && diameter && velocity && grid->getAttribute("id"), "attributes" + at);
      if (!species || !diameter || !velocity) continue;
      species->read();
      diameter->read();
      velocity->read();
      for (unsigned r = 0; r < n; ++r) {
        check(species->getValue<int>(r) == static_cast<int>(r % 2), "species" + at);
        check(diameter->getValue<float>(r) == static_cast<float>(1 + 0.001 * r), "diameter" + at);
        check(velocity->getValue<float>(3 * r) == static_cast<float>(r), "velocity" + at);
      }
    }
  } catch (const std::exception& e) {
    std::printf("FAIL: %s\n", e.what());
    return 1;
  }
  if (bad) {
    std::printf("%d failed\n", bad);
    return 1;
  }
  std::printf("XDMF library read %u frames of %u particles: all agree\n", frames, n);
  return 0;
}
