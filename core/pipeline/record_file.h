// project.json (and a batch's batch.json): what each stage did, so a later run can skip what is up
// to date (docs/formats.md "project.json"). Per stage:
//   {"status": "done"|"interrupted"|"failed", "options": {...}, "options_hash": "<16 hex>",
//    "inputs": [fingerprints], "summary": {...}, "message": "...", "started": "<UTC>",
//    "finished": "<UTC>", "wall_s": 12.3, "progress": {...}}
// A fingerprint is {"path", "kind": "file"|"folder"|"missing", "files", "bytes", "hash"}, the hash
// over (relative path, size, mtime) of every file below a folder. The file is rewritten
// atomically on every change, so a killed run leaves the previous complete version.
// Paths in a record (fingerprints, options) are written relative to the record's folder when they
// lie inside its root folder (RecordPaths), so a project or a whole batch folder can be moved or
// copied (keeping mtimes: cp -a, rsync -a) and still resumes.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/util/json.h"

namespace plantnerf::pipeline {

// How a record writes paths. A path inside `root` is written relative to `folder` (e.g.
// "frames/selection.json", or "../inputs/plant1" for a batch's input beside the project); any
// other path is written absolute and normal ("/data/batch/../videos/p1" as "/data/videos/p1").
struct RecordPaths {
  std::filesystem::path folder;  // the record file's folder (absolute, normal)
  std::filesystem::path root;    // paths inside it are written relative to `folder` (absolute, normal)

  // `path` as the record writes it (see above). Relative paths are taken relative to the current
  // directory first.
  std::string Store(const std::filesystem::path& path) const;
  // A copy of `j` in which every string that is an absolute path inside `root` is Store()d (other
  // strings, numbers, keys are unchanged): options as recorded and hashed.
  Json Relativize(const Json& j) const;
};

// Fingerprint of one file or folder (folders recursively: names, sizes, mtimes; contents are not
// read, so fingerprinting a large dataset is cheap). "path" is path.string(), or paths->Store(path)
// when `paths` is given.
Json FingerprintPath(const std::filesystem::path& path, const RecordPaths* paths = nullptr);
// Fingerprints of several paths, in order.
Json FingerprintPaths(const std::vector<std::filesystem::path>& paths,
                      const RecordPaths* record_paths = nullptr);
// True when two fingerprints describe the same content (every key but "path").
bool SameFingerprint(const Json& a, const Json& b);
// 16 hex digits of the FNV-1a 64-bit hash of the options' compact JSON text.
std::string OptionsHash(const Json& options);
// The current time as "2026-12-14T21:08:38Z".
std::string UtcNow();

// A JSON record file with a "stages" object; other top-level keys are kept as they are.
class RecordFile {
 public:
  // Reads `path` when it exists. Throws UserError naming the file when it is not a JSON object
  // with a "stages" object (e.g. hand-edited into something else). Paths are written relative to
  // the file's folder when inside it (paths().root is that folder; see SetRoot).
  explicit RecordFile(std::filesystem::path path);

  // The file.
  const std::filesystem::path& path() const { return path_; }
  // How paths are written (RecordPaths).
  const RecordPaths& paths() const { return paths_; }
  // Paths inside `root` (e.g. the batch folder around a project) are written relative to the
  // file's folder; empty: the file's folder.
  void SetRoot(const std::filesystem::path& root);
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
  RecordPaths paths_;
  Json json_;
};

}  // namespace plantnerf::pipeline
