// SPDX-License-Identifier: GPL-3.0-or-later
#include "coseg/spread.hpp"

#include <algorithm>
#include <numeric>

#include "coseg/dual_graph.hpp"
#include "coseg/errors.hpp"

namespace coseg {
namespace {

const ShapeSpread kSingleProcess;
const ShapeSpread* installed = nullptr;
const char* topic = "other";

}  // namespace

ShareTopic::ShareTopic(const char* name) : previous_(topic) { topic = name; }
ShareTopic::~ShareTopic() { topic = previous_; }
const char* ShareTopic::current() { return topic; }

void ShapeSpread::share(const std::vector<int>&, std::vector<std::string>&) const {}

const ShapeSpread& shapeSpread() { return installed ? *installed : kSingleProcess; }

const ShapeSpread& singleProcess() { return kSingleProcess; }

void installShapeSpread(const ShapeSpread* spread) { installed = spread; }

std::vector<int> shapeOwners(const std::vector<std::int64_t>& faces, int ranks) {
  if (ranks < 1) throw InvalidInput("shapeOwners: ranks must be >= 1, got " + std::to_string(ranks));
  std::vector<int> owner(faces.size(), 0);
  if (ranks == 1) return owner;
  std::vector<size_t> order(faces.size());
  std::iota(order.begin(), order.end(), size_t(0));
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return faces[a] > faces[b]; });
  std::vector<std::int64_t> load(static_cast<size_t>(ranks), 0);
  for (size_t s : order) {
    const auto least = std::min_element(load.begin(), load.end()) - load.begin();
    owner[s] = static_cast<int>(least);
    load[static_cast<size_t>(least)] += std::max<std::int64_t>(1, faces[s]);
  }
  return owner;
}

std::vector<int> graphOwners(const std::vector<const DualGraph*>& graphs, int ranks) {
  std::vector<std::int64_t> faces;
  for (const DualGraph* g : graphs) faces.push_back(g->nodeCount());
  return shapeOwners(faces, ranks);
}

std::vector<int> itemOwners(int count, int ranks) {
  if (ranks < 1) throw InvalidInput("itemOwners: ranks must be >= 1, got " + std::to_string(ranks));
  std::vector<int> owner(static_cast<size_t>(std::max(0, count)));
  for (size_t i = 0; i < owner.size(); ++i) owner[i] = static_cast<int>(i % static_cast<size_t>(ranks));
  return owner;
}

namespace bytes {

const char* Reader::take(size_t size) {
  if (size > in_.size() - at_) throw InvalidInput("shared bytes: " + std::to_string(size) + " more bytes wanted, " +
                                                  std::to_string(in_.size() - at_) + " left");
  const char* p = in_.data() + at_;
  at_ += size;
  return p;
}

}  // namespace bytes
}  // namespace coseg
