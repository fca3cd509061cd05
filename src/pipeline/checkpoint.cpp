// SPDX-License-Identifier: GPL-3.0-or-later
#include "coseg/checkpoint.hpp"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "coseg/errors.hpp"
#include "coseg/spread.hpp"
#include "pipeline/fnv.hpp"

namespace coseg {
namespace fs = std::filesystem;

Checkpoint::Checkpoint(std::string folder, std::string key) : folder_(std::move(folder)) {
  const fs::path keyFile = fs::path(folder_) / "run.key";
  std::error_code ec;
  if (fs::exists(keyFile, ec)) {
    std::ifstream in(keyFile);
    std::string kept;
    std::getline(in, kept);
    if (kept != key)
      throw InvalidInput(folder_ + ": the state of an interrupted run of other inputs or options; remove it to start "
                                   "afresh, or run with the inputs and options it was made with");
    return;
  }
  if (fs::exists(folder_, ec) && !fs::is_directory(folder_, ec))
    throw IoError(folder_ + ": not a folder, cannot keep the run's state there");
  fs::create_directories(folder_, ec);
  if (!fs::is_directory(folder_, ec)) throw IoError(folder_ + ": cannot make the folder of the run's state");
  // Rank 0 names the state; the others find it when they read.
  if (shapeSpread().rank() == 0) write("run.key", key + "\n");
}

std::optional<std::string> Checkpoint::read(const std::string& name) const {
  std::ifstream in(fs::path(folder_) / name, std::ios::binary);
  if (!in) return std::nullopt;
  std::ostringstream bytes;
  bytes << in.rdbuf();
  if (in.bad()) return std::nullopt;
  return bytes.str();
}

void Checkpoint::write(const std::string& name, const std::string& bytes) const {
  const fs::path target = fs::path(folder_) / name;
  const fs::path temporary = fs::path(folder_) / ("." + name + "." + std::to_string(::getpid()) + ".part");
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    if (!out || !out.write(bytes.data(), static_cast<std::streamsize>(bytes.size())) || !out.flush())
      throw IoError(target.string() + ": cannot write the run's state");
  }
  std::error_code ec;
  fs::rename(temporary, target, ec);
  if (ec) {
    fs::remove(temporary, ec);
    throw IoError(target.string() + ": cannot write the run's state");
  }
}

void Checkpoint::remove() const {
  std::error_code ec;
  fs::remove_all(folder_, ec);
}

std::string checkpointFolder(const std::string& outDir) {
  fs::path p = fs::absolute(fs::path(outDir)).lexically_normal();
  if (!p.has_filename()) p = p.parent_path();
  return p.string() + ".coseg-checkpoint";
}

std::string checkpointKey(const std::vector<std::string>& parts, const std::vector<std::string>& files) {
  std::uint64_t h = fnv::kOffset;
  for (const std::string& p : parts) {
    h = fnv::hash(p.data(), p.size(), h);
    h = fnv::hash("\n", 1, h);
  }
  std::vector<char> buffer(1 << 16);
  for (const std::string& f : files) {
    std::ifstream in(f, std::ios::binary);
    if (!in) throw IoError(f + ": cannot read it to check the run's state");
    while (in) {
      in.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
      h = fnv::hash(buffer.data(), static_cast<size_t>(in.gcount()), h);
    }
    h = fnv::hash("\n", 1, h);
  }
  std::ostringstream s;
  s << std::hex << std::setw(16) << std::setfill('0') << h;
  return s.str();
}

}  // namespace coseg
