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

void ShapeSpread::deliver(const std::vector<int>&, const std::vector<int>&, std::vector<std::string>&) const {}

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

void deliverToItemOwners(const ShapeSpread& spread, const std::vector<int>& shapeOwners, int count,
                         std::vector<std::string>& items) {
  const size_t n = shapeOwners.size();
  const std::vector<int> itemOwner = itemOwners(count, spread.ranks());
  if (items.size() != itemOwner.size() * n)
    throw InvalidInput("deliverToItemOwners: " + std::to_string(items.size()) + " items for " + std::to_string(count) +
                       " items of " + std::to_string(n) + " shapes");
  std::vector<int> owners(items.size()), readers(items.size());
  for (size_t j = 0; j < itemOwner.size(); ++j)
    for (size_t s = 0; s < n; ++s) owners[j * n + s] = shapeOwners[s], readers[j * n + s] = itemOwner[j];
  spread.deliver(owners, readers, items);
}

namespace bytes {

void putVarint(std::string& out, std::uint64_t value) {
  for (; value >= 0x80; value >>= 7) out.push_back(static_cast<char>(0x80 | (value & 0x7f)));
  out.push_back(static_cast<char>(value));
}

void putRuns(std::string& out, const Eigen::VectorXi& values) {
  putVarint(out, static_cast<std::uint64_t>(values.size()));
  for (Eigen::Index t = 0; t < values.size();) {
    Eigen::Index end = t + 1;
    while (end < values.size() && values[end] == values[t]) ++end;
    const auto v = static_cast<std::int64_t>(values[t]);
    putVarint(out, (static_cast<std::uint64_t>(v) << 1) ^ static_cast<std::uint64_t>(v >> 63));
    putVarint(out, static_cast<std::uint64_t>(end - t));
    t = end;
  }
}

std::uint64_t Reader::getVarint() {
  std::uint64_t value = 0;
  for (int shift = 0; shift < 64; shift += 7) {
    const auto byte = static_cast<std::uint8_t>(*take(1));
    value |= static_cast<std::uint64_t>(byte & 0x7f) << shift;
    if ((byte & 0x80) == 0) return value;
  }
  throw InvalidInput("shared bytes: a varint longer than 64 bits");
}

Eigen::VectorXi Reader::getRuns() {
  const std::uint64_t size = getVarint();
  Eigen::VectorXi values(static_cast<Eigen::Index>(size));
  for (std::uint64_t t = 0; t < size;) {
    const std::uint64_t z = getVarint(), length = getVarint();
    if (length == 0 || length > size - t) throw InvalidInput("shared bytes: a run past the values' end");
    const auto v = static_cast<int>(static_cast<std::int64_t>(z >> 1) ^ -static_cast<std::int64_t>(z & 1));
    values.segment(static_cast<Eigen::Index>(t), static_cast<Eigen::Index>(length)).setConstant(v);
    t += length;
  }
  return values;
}

const char* Reader::take(size_t size) {
  if (size > in_.size() - at_) throw InvalidInput("shared bytes: " + std::to_string(size) + " more bytes wanted, " +
                                                  std::to_string(in_.size() - at_) + " left");
  const char* p = in_.data() + at_;
  at_ += size;
  return p;
}

}  // namespace bytes
}  // namespace coseg
