#include "grancyl/io/engine_frame.hpp"

#include <vector>

namespace grancyl::io {

Frame make_frame(const Particles& p, std::int64_t step, double time, double revolutions,
                 double diameter_scale) {
  Frame f;
  f.step = step;
  f.time = time;
  f.revolutions = revolutions;
  f.id = p.id;
  f.species = p.species;
  auto narrow = [](const std::vector<double>& v) { return std::vector<float>(v.begin(), v.end()); };
  f.x = narrow(p.x);
  f.y = narrow(p.y);
  f.z = narrow(p.z);
  f.vx = narrow(p.vx);
  f.vy = narrow(p.vy);
  f.vz = narrow(p.vz);
  f.diameter.resize(p.diameter.size());
  for (std::size_t i = 0; i < p.diameter.size(); ++i)
    f.diameter[i] = static_cast<float>(diameter_scale * p.diameter[i]);
  return f;
}

}  // namespace grancyl::io
