// project.json (and a batch's batch.json): what each stage did, so a later run can skip what is up
// to date (docs/formats.md "project.json"). Per stage:
//   {"status": "done"|"interrupted"|"failed", "options": {...}, "options_hash": "<16 hex>",
//    "inputs": [fingerprints], "summary": {...}, "message": "...", "started": "<UTC>",
//    "finished": "<UTC>", "wall_s": 12.3, "progress": {...}}
// A fingerprint is {"path", "kind": "file"|"folder"|"missing", "files", "bytes", "hash"}, the hash
// over (relative path, size, mtime) of every file below a folder. The file is rewritten
// atomically on every change, so a killed run leaves the previous complete version.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/util/json.h"

namespace plantnerf::pipeline {

// Fingerprint of one file or folder (folders recursively: names, sizes, mtimes; contents are not
// read, so fingerprinting a large dataset is cheap).
Json FingerprintPath(const std::filesystem::path& path);
// Fingerprints of several paths, in order.
Json FingerprintPaths(const std::vector<std::filesystem::path>& paths);
// 16 hex digits of the FNV-1a 64-bit hash of the options' compact JSON text.
std::string OptionsHash(const Json& options);
// The current time as "2026-12-14T21:08:38Z".
std::string UtcNow();

// A JSON record file with a "stages" object; other top-level keys are kept as they are.
class RecordFile {
 public:
  // Reads `path` when it exists. Throws UserError naming the file when it is not a JSON object
  // with a "stages" object (e.g. hand-edited into something else).
  explicit RecordFile(std::filesystem::path path);

  // The file.
  const std::filesystem::path& path() const { return path_; }
  // The whole content.
  const Json& json() const { return json_; }
  Json& json() { return json_; }
  // The record of `stage`, or null when there is none.
  const Json* Stage(const std::string& stage) const;
  // Replaces the record of `stage`.
  void SetStage(const std::string& stage, Json record);
  // Writes the file atomically.
  void Save() const;

 private:
  std::filesystem::path path_;
  Json json_;
};

}  // namespace plantnerf::pipeline
