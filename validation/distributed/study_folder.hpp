#pragma once
/// @file
/// What the studies' folders share: the identity of a study's input files, writing a file so
/// that a process dying meanwhile leaves the old one, and which study a folder holds (its
/// study.json), for `rhomp validate merge`.

#include <string>

namespace rhomp::validation {

/// A 64-bit FNV-1a hash of a file's bytes, in hex (InputError if it cannot be read).
std::string fileHash(const std::string& path);

/// `text` written to `path` + ".partial" and renamed over `path` (InputError naming the file).
void writeFileAtomically(const std::string& path, const std::string& text);

/// The "study" of `folder`/study.json's identity ("eks-ipopt", "stiffness"); InputError naming
/// the file where it is missing or not a study's.
std::string studyKind(const std::string& folder);

}  // namespace rhomp::validation
