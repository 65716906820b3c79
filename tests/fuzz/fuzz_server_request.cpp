// libFuzzer target: the bake server's request handling without a socket.  The input is an
// HTTP/1.1 request (request line, headers, blank line, body); the target decodes its path and
// query as cpp-httplib does and then runs what the routes run:
//  - POST /v1/bakes: the Content-Type, the JSON body or the query of a GLB upload
//    (parseSubmission), path confinement and loading under a fixture --root (JobInputs::load),
//    or the upload's checks and planning (checkUpload, planUpload), the bake key, the job's
//    journal record;
//  - GET / DELETE /v1/bakes/<id>[/files/<name>]: the route patterns and the error reply.
// "$ROOT" in the body stands for the fixture root's absolute path.  Only RequestError may
// escape; a scene resolved under --root must lie inside it; a request's options and a job's
// journal record must survive their JSON round trip; every reply body must be valid JSON.
#include <httplib.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <regex>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "server/http_api.h"
#include "server/job.h"
#include "server/job_input.h"
#include "server/request_error.h"
#include "server/scene_root.h"

#ifndef AOFIELD_FUZZ_CORPUS_DIR
#error "AOFIELD_FUZZ_CORPUS_DIR (tests/fuzz/corpus) must be defined"
#endif

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using namespace aof::server;

std::string readFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) __builtin_trap();
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void writeFile(const fs::path& p, std::string_view bytes) {
  std::ofstream(p, std::ios::binary)
      .write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

uint32_t u32(const std::string& s, size_t at) {
  uint32_t v;
  std::memcpy(&v, s.data() + at, 4);
  return v;
}

// A --root with scenes in it and things next to it that requests must not reach:
//   root/box.glb, root/sub/box.gltf (data URI), root/sub/ext.gltf + ext.bin (an external
//   buffer), root/sub/escape.gltf (a buffer outside the root), root/link.glb (a symlink out),
//   root/dir.gltf/ (a directory), root/notes.txt; outside/secret.glb, outside/secret.bin.
struct Fixture {
  fs::path top;
  fs::path root;
  std::optional<SceneRoot> sceneRoot;
  std::optional<JobInputs> inputs;

  Fixture() {
    const char* tmp = std::getenv("TMPDIR");
    top = fs::path(tmp && *tmp ? tmp : "/tmp") /
          ("aofield-fuzz-server-" + std::to_string(::getpid()));
    fs::remove_all(top);
    root = top / "root";
    fs::create_directories(root / "sub");
    fs::create_directories(root / "dir.gltf");
    fs::create_directories(top / "outside");
    const fs::path corpus = fs::path(AOFIELD_FUZZ_CORPUS_DIR) / "fuzz_scene";
    const std::string glb = readFile(corpus / "box.glb");
    writeFile(root / "box.glb", glb);
    writeFile(root / "sub" / "box.gltf", readFile(corpus / "box.gltf"));
    // The GLB's JSON chunk with its BIN chunk moved into a file of its own.
    const uint32_t jsonLength = u32(glb, 12);
    json doc = json::parse(glb.substr(20, jsonLength));
    const std::string bin = glb.substr(20 + jsonLength + 8, u32(glb, 20 + jsonLength));
    doc["buffers"][0]["uri"] = "ext.bin";
    writeFile(root / "sub" / "ext.gltf", doc.dump());
    writeFile(root / "sub" / "ext.bin", bin);
    doc["buffers"][0]["uri"] = "../../outside/secret.bin";
    writeFile(root / "sub" / "escape.gltf", doc.dump());
    writeFile(top / "outside" / "secret.bin", bin);
    writeFile(top / "outside" / "secret.glb", glb);
    fs::create_symlink(top / "outside" / "secret.glb", root / "link.glb");
    writeFile(root / "notes.txt", "not a scene");
    sceneRoot.emplace(root);
    inputs.emplace(*sceneRoot, top / "uploads");
  }
  ~Fixture() {
    std::error_code ec;
    fs::remove_all(top, ec);
  }
  Fixture(const Fixture&) = delete;
  Fixture& operator=(const Fixture&) = delete;
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

void replyMustBeJson(const json& body) {
  const std::string text = jsonReplyBody(body);
  if (json::parse(text, nullptr, false).is_discarded()) __builtin_trap();
}

void checkRefusal(const RequestError& e) {
  const int s = e.status();
  if (s != 400 && s != 403 && s != 404 && s != 415) __builtin_trap();
  replyMustBeJson({{"error", e.what()}});
}

bool isHex64(const std::string& s) {
  return s.size() == 64 && s.find_first_not_of("0123456789abcdef") == std::string::npos;
}

// An accepted request's options and its job survive the journal's JSON round trip; any
// exception here is a bug (the server would answer 500, or fail to resume the job).
void journalRoundTrip(const Submission& sub) {
  try {
    const json options = sub.request.optionsJson();
    if (requestFromOptions(json::parse(options.dump())).optionsJson() != options) __builtin_trap();
    Job job;
    job.id = std::string(32, '0');
    job.submittedAt = "2026-01-01T00:00:00Z";
    job.input = sub.input;
    job.request = sub.request;
    const json record = job.journalRecord();
    if (Job::fromJournal(json::parse(record.dump())["job"]).journalRecord() != record)
      __builtin_trap();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "journal round trip: %s\n", e.what());
    __builtin_trap();
  }
}

void postBake(const std::string& contentType, const httplib::Params& query, std::string body) {
  Fixture& fx = fixture();
  for (size_t at = body.find("$ROOT"); at != std::string::npos; at = body.find("$ROOT", at))
    body.replace(at, 5, fx.root.string());
  try {
    const std::string type = mediaType(contentType);
    const std::optional<BodyKind> kind = bodyKindOf(type);
    if (!kind) return replyMustBeJson({{"error", "Content-Type must be ..., not '" + type + "'"}});
    const Submission sub = parseSubmission(*kind, query, body);

    journalRoundTrip(sub);

    const aof::bake::BakeOptions bakeOptions = sub.request.bakeOptions(aof::gl::Backend::Auto);
    LoadedScene loaded;
    if (*kind == BodyKind::Glb) {
      checkUpload(body, sub.input.displayName);
      loaded = planUpload(body, sub.input.displayName, fx.top / "uploads" / ".no-external-files",
                          bakeOptions);
    } else {
      // Confinement, checked apart from SceneRoot's own component-wise test.
      const fs::path real = fx.sceneRoot->resolve(sub.input.path);
      const std::string under = fx.sceneRoot->dir().string() + "/";
      if (real.string().compare(0, under.size(), under) != 0 || !fs::is_regular_file(real))
        __builtin_trap();
      if (fs::canonical(real) != real) __builtin_trap();
      loaded = fx.inputs->load(sub.input, bakeOptions);
    }
    if (loaded.plans.empty()) __builtin_trap();
    for (const aof::bake::ObjectPlan& p : loaded.plans)
      if (!isHex64(aof::bake::bakeKey(p, bakeOptions))) __builtin_trap();
  } catch (const RequestError& e) {
    checkRefusal(e);
  }
}

void jobRoute(const std::string& method, const std::string& path) {
  static const std::regex job(kJobRoute), file(kJobFileRoute);
  std::smatch m;
  if (method == "GET" && std::regex_match(path, m, file)) {
    if (m[1].length() == 0 || m[2].length() == 0) __builtin_trap();
    replyMustBeJson({{"error", "job " + m[1].str() + " has no file '" + m[2].str() + "'"}});
  } else if ((method == "GET" || method == "DELETE") && std::regex_match(path, m, job)) {
    if (m[1].str().find('/') != std::string::npos) __builtin_trap();
    replyMustBeJson({{"error", "no job '" + m[1].str() + "'"}});
  } else {
    replyMustBeJson({{"error", "no such endpoint: " + method + " " + path}});
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view in(reinterpret_cast<const char*>(data), size);
  size_t headEnd = in.find("\r\n\r\n");
  size_t bodyAt = headEnd + 4;
  if (headEnd == std::string_view::npos) {
    headEnd = in.find("\n\n");
    bodyAt = headEnd + 2;
  }
  if (headEnd == std::string_view::npos) headEnd = bodyAt = in.size();
  const std::string_view head = in.substr(0, headEnd);
  const std::string body(in.substr(std::min(bodyAt, in.size())));

  const size_t lineEnd = std::min(head.find('\n'), head.size());
  std::string_view line = head.substr(0, lineEnd);
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  const size_t sp1 = line.find(' ');
  if (sp1 == std::string_view::npos) return 0;
  const std::string method(line.substr(0, sp1));
  std::string_view target = line.substr(sp1 + 1);
  target = target.substr(0, target.find(' '));
  if (target.size() > CPPHTTPLIB_REQUEST_URI_MAX_LENGTH) return 0;  // httplib answers 414
  const size_t q = target.find('?');
  const std::string path = httplib::detail::decode_url(std::string(target.substr(0, q)), false);
  httplib::Params query;
  if (q != std::string_view::npos)
    httplib::detail::parse_query_text(std::string(target.substr(q + 1)), query);

  std::string contentType;
  for (size_t at = lineEnd + 1; at < head.size();) {
    const size_t end = std::min(head.find('\n', at), head.size());
    const std::string_view h = head.substr(at, end - at);
    if (h.size() > 13 && strncasecmp(h.data(), "content-type:", 13) == 0) {
      contentType = std::string(h.substr(13));
      if (!contentType.empty() && contentType.back() == '\r') contentType.pop_back();
    }
    at = end + 1;
  }

  if (method == "POST" && path == "/v1/bakes")
    postBake(contentType, query, body);
  else
    jobRoute(method, path);
  return 0;
}
