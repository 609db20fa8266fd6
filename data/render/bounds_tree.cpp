#include "data/render/bounds_tree.h"

#include <algorithm>

namespace camdepth::render {

BoundsTree::BoundsTree(const std::vector<Box>& boxes) {
  if (boxes.empty()) return;
  std::vector<uint32_t> order(boxes.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = uint32_t(i);
  nodes_.reserve(2 * boxes.size() - 1);
  build(boxes, order, 0, order.size());
}

// Depth-first, the first child right after its parent: split at the median centre along the
// axis where the centres spread most.
void BoundsTree::build(const std::vector<Box>& boxes, std::vector<uint32_t>& order, size_t begin,
                       size_t end) {
  const size_t index = nodes_.size();
  nodes_.emplace_back();
  Box bounds = boxes[order[begin]];
  const Vec3 first_centre = bounds.lo + bounds.hi;
  Box centres{first_centre, first_centre};  // doubled
  for (size_t i = begin + 1; i < end; ++i) {
    const Box& b = boxes[order[i]];
    bounds = enclosing(enclosing(bounds, b.lo), b.hi);
    centres = enclosing(centres, b.lo + b.hi);
  }
  nodes_[index].bounds = bounds;
  if (end - begin == 1) {
    nodes_[index].leaf = true;
    nodes_[index].item = order[begin];
    return;
  }
  const Vec3 spread = centres.hi - centres.lo;
  const int axis = spread.x >= spread.y && spread.x >= spread.z ? 0 : spread.y >= spread.z ? 1 : 2;
  const size_t middle = begin + (end - begin) / 2;
  std::nth_element(order.begin() + long(begin), order.begin() + long(middle),
                   order.begin() + long(end), [&](uint32_t a, uint32_t b) {
                     const double ca = boxes[a].lo[axis] + boxes[a].hi[axis];
                     const double cb = boxes[b].lo[axis] + boxes[b].hi[axis];
                     return ca < cb || (ca == cb && a < b);
                   });
  build(boxes, order, begin, middle);
  nodes_[index].item = uint32_t(nodes_.size());
  build(boxes, order, middle, end);
}

void BoundsTree::candidates(const Ray& r, double t_max, std::vector<uint32_t>& out) const {
  out.clear();
  any(r, t_max, [&](uint32_t i) {
    out.push_back(i);
    return false;
  });
  std::sort(out.begin(), out.end());
}

}  // namespace camdepth::render
