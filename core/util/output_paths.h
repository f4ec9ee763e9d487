// Output paths: folders, and what a killed writer leaves behind. WriteFileAtomic and AtomicFile
// (file.h) refuse (UserError, nothing written) an output path that exists and is not a regular
// file: a device such as /dev/full, a folder, a link or a pipe is never renamed over. Their first
// write into a folder removes the stale temporaries of dead processes there
// (RemoveStaleTemporaries).
#pragma once

#include <filesystem>
#include <string_view>

namespace plantnerf {

// Creates `dir` and its parents. Throws UserError naming `dir` and `what` ("output folder") when
// a part of the path is an existing file (`-o notes.txt/x`) or the folder cannot be created.
void CreateDirectories(const std::filesystem::path& dir, std::string_view what);

// Removes the temporaries (".<stem>.tmp<PID>.<N><ext>", as file.h names them) in `dir` whose
// writing process is no longer alive, e.g. after a SIGKILL during a checkpoint write; returns how
// many. Temporaries of this process and of live processes are kept.
int RemoveStaleTemporaries(const std::filesystem::path& dir);

// True when a process with id `pid` exists on this machine (kill(pid, 0)).
bool ProcessIsAlive(long pid);

}  // namespace plantnerf
