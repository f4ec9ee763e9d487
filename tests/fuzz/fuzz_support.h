// Shared by the libFuzzer targets in tests/fuzz: a scratch folder per process, the "sections"
// input format of multi-file targets, and the rule that decides what counts as a crash.
//
// A target gets raw bytes. Single-file targets write them to one file and call the reader on it.
// Multi-file targets (a COLMAP model, a ROMI scan, a calibration store, ...) read the bytes as
// sections:
//
//   === cameras.txt
//   <content>
//   === images.txt
//   <content>
//
// Each section starts with a line "=== <name>" at the start of the input or right after a
// newline; its content runs up to the newline before the next "\n=== " (that newline belongs to
// the separator). Bytes before the first header go to the target's primary file. Names are
// relative paths of [A-Za-z0-9_.-] parts separated by '/', without "..", at most 3 deep; other
// names are ignored, as are sections after the 16th.
//
// What is a finding: a target returns normally when the reader succeeds or throws UserError (a
// clean "bad input" message, exit 1 in the CLI). Any other exception escapes the target, and
// libFuzzer reports it as a crash (the CLI would exit 3: an internal error on user input), as it
// does for sanitizer reports, timeouts and out-of-memory.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

namespace plantnerf::fuzz {

// One file of a multi-file input.
struct Section {
  std::string name;     // relative path inside the scratch folder
  std::string content;  // its bytes
};

// Splits `data` into sections as described at the top; bytes before the first header become a
// section named `primary` (omitted when empty and `primary` is empty).
std::vector<Section> SplitSections(std::string_view data, const std::string& primary);

// The inverse of SplitSections for inputs without a primary part: "=== a\n<a>\n=== b\n<b>".
// Seeds are written with it.
std::string JoinSections(const std::vector<Section>& sections);

// True when `name` is an acceptable section name (see the top of this file).
bool IsSafeSectionName(const std::string& name);

// This process's scratch folder: $TMPDIR (else /tmp) / plantnerf-fuzz-<pid>-<tag>, created on
// first use and removed at exit. `tag` keeps two targets of one process apart.
const std::filesystem::path& ScratchDir(const std::string& tag);

// Empties `dir` (creating it when missing).
void ResetDir(const std::filesystem::path& dir);

// Writes `bytes` to `path` (plain write, creating parent folders; no atomic rename needed here).
void WriteBytes(const std::filesystem::path& path, std::string_view bytes);

// Empties `dir` and writes every safe section below it; returns how many were written.
int WriteSections(const std::filesystem::path& dir, const std::vector<Section>& sections);

// Runs `fn`, swallowing UserError (the reader's clean rejection) and the known issues below.
// Everything else propagates.
void RunReader(const std::function<void()>& fn);

// A finding that is already filed and whose fix lands from another branch: the fuzzer must not
// stop at it over and over. RunReader swallows an exception whose what() contains `signature`
// (and counts it). Remove the entry when the fix is merged; its regression inputs then check it.
struct KnownIssue {
  const char* signature;  // a substring of the exception's what()
  const char* issue;      // where it is filed and fixed
};
// The current list (see fuzz_support.cc).
const std::vector<KnownIssue>& KnownIssues();
// How many exceptions RunReader swallowed as known issues in this process.
int64_t KnownIssueHits();
// How many UserErrors RunReader swallowed in this process, and the last one's message (the
// replay tool says which inputs were rejected, e.g. to check that the seeds are accepted).
int64_t RejectedInputs();
const std::string& LastRejection();

// Silences the core's log sink once per process (readers warn on odd but valid input).
void QuietLogs();

// A fuzz target: returns 0 (libFuzzer's convention); throws on a finding.
using FuzzFunction = int (*)(const uint8_t* data, size_t size);

}  // namespace plantnerf::fuzz
