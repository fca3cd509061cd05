// SPDX-License-Identifier: GPL-3.0-or-later
// `coseg label`'s HTTP server (cpp-httplib): the checks every request
// passes (loopback, token, Host and Origin), the page's files, and the API
// of docs/label.md over the Family and the Runner.
#include "label/server.hpp"

#include <httplib.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <thread>

#include <fmt/format.h>

#include "coseg/errors.hpp"
#include "coseg/report.hpp"
#include "label/assets.hpp"
#include "label/family.hpp"
#include "label/runner.hpp"

namespace coseg {
namespace fs = std::filesystem;

namespace {

using httplib::Request;
using httplib::Response;

std::string randomToken() {
  std::random_device device;
  std::string token;
  for (int i = 0; i < 4; ++i) token += fmt::format("{:08x}", device());
  return token;
}

/// The same answer for equal strings whatever they hold, in time that does
/// not depend on where they first differ.
bool sameSecret(const std::string& a, const std::string& b) {
  if (a.size() != b.size()) return false;
  unsigned diff = 0;
  for (std::size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned char>(a[i] ^ b[i]);
  return diff == 0;
}

void sendError(Response& res, int status, const std::string& message) {
  res.status = status;
  res.set_content(nlohmann::json({{"error", message}}).dump(), "application/json");
}

void sendJson(Response& res, const nlohmann::json& j) { res.set_content(j.dump(), "application/json"); }

/// A request's file under one of `roots`, or "" (with `status` set) when the
/// path climbs out (`..`), is absolute, passes a symbolic link or names no
/// regular file.
fs::path servedFile(const std::string& relative, const std::vector<fs::path>& roots, int& status) {
  status = 403;
  if (relative.empty() || relative.front() == '/' || relative.find('\\') != std::string::npos ||
      relative.find('\0') != std::string::npos)
    return {};
  const fs::path rel(relative);
  for (const fs::path& part : rel)
    if (part == ".." || part == "." || part.empty()) return {};
  for (const fs::path& root : roots) {
    fs::path at = root;
    bool linked = false;
    std::error_code ec;
    for (const fs::path& part : rel) {
      at /= part;
      if (fs::is_symlink(fs::symlink_status(at, ec))) linked = true;
    }
    if (!fs::exists(fs::symlink_status(at, ec))) continue;
    if (linked) return {};
    if (!fs::is_regular_file(at, ec)) continue;
    status = 200;
    return at;
  }
  status = 404;
  return {};
}

/// The server's state and routes.
class LabelServer {
 public:
  explicit LabelServer(const LabelServerOptions& o)
      : options_(o),
        token_(o.token.empty() ? randomToken() : o.token),
        family_(o.family, o.out),
        runner_(family_, o.run, o.render, o.report, o.onMessage) {
    const std::string three = findThreeJs();
    if (three.empty())
      throw IoError("three.js (three.module.min.js) is not installed beside coseg: the page cannot draw; "
                    "build with npm available or install coseg");
    threeJs_ = label::readFile(three);
    std::error_code ec;
    if (fs::is_directory(o.family, ec)) roots_.push_back(o.family);
    roots_.insert(roots_.begin(), o.out);
  }

  void serve(const std::atomic<bool>& stop) {
    httplib::Server server;
    server.set_payload_max_length(kLabelMaxBody);
    server.set_pre_routing_handler([this](const Request& req, Response& res) { return admit(req, res); });
    server.set_exception_handler([](const Request&, Response& res, std::exception_ptr failure) {
      try {
        std::rethrow_exception(failure);
      } catch (const std::exception& e) {
        sendError(res, 500, e.what());
      }
    });
    server.set_error_handler([](const Request&, Response& res) {
      if (!res.body.empty()) return;
      const int status = res.status;
      sendError(res, status,
                status == 413   ? fmt::format("request body over {} MiB", kLabelMaxBody >> 20)
                : status == 404 ? "no such resource"
                : status == 400 ? "malformed request"
                                : fmt::format("HTTP error {}", status));
    });
    routes(server);
    port_ = options_.port == 0 ? server.bind_to_any_port("127.0.0.1") : options_.port;
    if (port_ < 0 || (options_.port != 0 && !server.bind_to_port("127.0.0.1", port_)))
      throw IoError(fmt::format("127.0.0.1:{}: cannot listen there (in use?); choose another port with --port",
                                options_.port));
    std::atomic<bool> ended{false};
    std::thread listener([&server, &ended] {
      server.listen_after_bind();
      ended = true;
    });
    if (options_.onListening) options_.onListening(fmt::format("http://127.0.0.1:{}/?token={}", port_, token_));
    while (!stop && !ended) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    runner_.cancel();
    // Server::stop does nothing until the listener runs: asked again until it ends.
    while (!ended) {
      server.stop();
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    listener.join();
  }

 private:
  /// Every request: from this host, for this host (no DNS rebinding), from
  /// this page or no page at all (Origin), and with the token.
  httplib::Server::HandlerResponse admit(const Request& req, Response& res) {
    using R = httplib::Server::HandlerResponse;
    const std::string self1 = fmt::format("127.0.0.1:{}", port_), self2 = fmt::format("localhost:{}", port_);
    const std::string host = req.get_header_value("Host");
    if (host != self1 && host != self2) {
      sendError(res, 403, "forbidden: Host '" + host + "' is not this server");
      return R::Handled;
    }
    if (req.has_header("Origin")) {
      const std::string origin = req.get_header_value("Origin");
      if (origin != "http://" + self1 && origin != "http://" + self2) {
        sendError(res, 403, "forbidden: requests from '" + origin + "' are refused");
        return R::Handled;
      }
    }
    const std::string given = req.has_header("X-Coseg-Token") ? req.get_header_value("X-Coseg-Token")
                                                                : req.get_param_value("token");
    if (!sameSecret(given, token_)) {
      sendError(res, 403, "forbidden: the token is missing or wrong (open the URL coseg label printed)");
      return R::Handled;
    }
    if (req.target.find("..") != std::string::npos || req.path.find("..") != std::string::npos) {
      sendError(res, 403, "forbidden: paths with '..' are refused");
      return R::Handled;
    }
    res.set_header("Cache-Control", "no-store");
    res.set_header("X-Content-Type-Options", "nosniff");
    res.set_header("Content-Security-Policy", "frame-ancestors 'none'");
    return R::Unhandled;
  }

  /// The shape a route's number names, or -1 (with 404 sent).
  int shapeOf(const Request& req, Response& res) {
    const std::string text = req.matches[1];
    int i = -1;
    try {
      i = std::stoi(text);
    } catch (const std::exception&) {
    }
    if (i < 0 || i >= family_.size()) {
      sendError(res, 404, fmt::format("no shape {} (the family has {})", text, family_.size()));
      return -1;
    }
    return i;
  }

  nlohmann::json familyJson() {
    nlohmann::json j = family_.familyJson();
    j["run"] = runner_.status();
    return j;
  }

  void routes(httplib::Server& server);

  LabelServerOptions options_;
  std::string token_;
  label::Family family_;
  label::Runner runner_;
  std::string threeJs_;
  std::vector<fs::path> roots_;
  int port_ = 0;
};

void LabelServer::routes(httplib::Server& s) {
  s.Get("/", [this](const Request&, Response& res) {
    std::string page = label::pageFile("index.html");
    for (std::size_t at; (at = page.find("__COSEG_TOKEN__")) != std::string::npos;) page.replace(at, 15, token_);
    res.set_content(page, "text/html; charset=utf-8");
  });
  s.Get(R"(/([a-z]+\.(js|css)))", [this](const Request& req, Response& res) {
    const std::string name = req.matches[1];
    const std::string body = label::pageFile(name);
    if (body.empty()) return sendError(res, 404, "no file " + name);
    res.set_content(body, name.size() > 3 && name.substr(name.size() - 3) == ".js" ? "text/javascript" : "text/css");
  });
  s.Get("/three.module.min.js", [this](const Request&, Response& res) { res.set_content(threeJs_, "text/javascript"); });
  s.Get("/api/family", [this](const Request&, Response& res) { sendJson(res, familyJson()); });
  s.Get("/api/state", [this](const Request&, Response& res) {
    sendJson(res, {{"version", family_.version()}, {"run", runner_.status()}});
  });
  s.Get(R"(/api/mesh/(\w+))", [this](const Request& req, Response& res) {
    if (const int i = shapeOf(req, res); i >= 0) res.set_content(family_.meshBytes(i), "application/octet-stream");
  });
  s.Get(R"(/api/labels/(\w+))", [this](const Request& req, Response& res) {
    if (const int i = shapeOf(req, res); i >= 0) res.set_content(family_.labelBytes(i), "application/octet-stream");
  });
  s.Get(R"(/api/strokes/(\w+))", [this](const Request& req, Response& res) {
    if (const int i = shapeOf(req, res); i >= 0) res.set_content(family_.strokeBytes(i), "application/octet-stream");
  });
  s.Put(R"(/api/strokes/(\w+))", [this](const Request& req, Response& res) {
    const int i = shapeOf(req, res);
    if (i < 0) return;
    try {
      sendJson(res, {{"version", family_.setStrokes(i, req.body)}});
    } catch (const InvalidInput& e) {
      sendError(res, 400, e.what());
    }
  });
  s.Put("/api/parts", [this](const Request& req, Response& res) {
    try {
      const nlohmann::json j = nlohmann::json::parse(req.body);
      family_.setParts(j.at("parts").get<std::vector<std::string>>(), j.at("from").get<std::vector<int>>());
      sendJson(res, familyJson());
    } catch (const nlohmann::json::exception& e) {
      sendError(res, 400, std::string("parts: not {\"parts\": [names], \"from\": [ids]}: ") + e.what());
    } catch (const InvalidInput& e) {
      sendError(res, 400, e.what());
    }
  });
  s.Get("/api/run", [this](const Request&, Response& res) { sendJson(res, runner_.status()); });
  s.Post("/api/run", [this](const Request&, Response& res) {
    try {
      if (!runner_.start()) return sendError(res, 409, "a run is going: wait for it or cancel it");
      sendJson(res, runner_.status());
    } catch (const InvalidInput& e) {
      sendError(res, 400, e.what());
    }
  });
  s.Post("/api/run/cancel", [this](const Request&, Response& res) {
    runner_.cancel();
    sendJson(res, runner_.status());
  });
  s.Get(R"(/file/(.+))", [this](const Request& req, Response& res) {
    int status = 0;
    const fs::path file = servedFile(req.matches[1], roots_, status);
    if (file.empty()) return sendError(res, status, status == 404 ? "no such file" : "forbidden: that path is refused");
    res.set_content(label::readFile(file.string()), file.extension() == ".json" ? "application/json" : "application/octet-stream");
  });
}

}  // namespace

void serveLabelPage(const LabelServerOptions& options, const std::atomic<bool>& stop) {
  LabelServer server(options);
  server.serve(stop);
}

}  // namespace coseg
