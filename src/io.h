// Stage 1: surface readers and mesh writers.
#pragma once

#include <functional>
#include <ostream>
#include <string>
#include <string_view>

#include "status.h"
#include "types.h"

namespace hexsort {

// Reads a triangle surface; the format follows the extension (case-insensitive):
// .stl (ASCII or binary, told apart by file size), .obj, .off, .ply (ASCII or
// binary of either byte order). Vertices with bitwise-equal coordinates are merged, never
// by a tolerance. Errors are BadInput and name the file and the line or triangle.
Result<SurfaceMesh> read_surface(const std::string& path);

// Parses a surface held in memory, as read_surface parses a file's bytes.
// `extension` picks the format (".stl", "stl", ".PLY", ...); messages begin with
// `name_for_messages` where read_surface's begin with the path. No file access:
// the entry point of the fuzz targets.
Result<SurfaceMesh> parse_surface(std::string_view bytes, std::string_view extension,
                                  const std::string& name_for_messages);

// Writes a triangle surface: .stl (binary), .obj, .off, .ply (ASCII).
Status write_surface(const std::string& path, const SurfaceMesh& mesh);

// Writes a mixed cell mesh: .vtu (VTK XML), .msh (Gmsh 4.1 ASCII), .inp (Abaqus).
// Connectivity is in VTK's node order; wedges are converted to the Gmsh/Abaqus
// prism order (corners 1<->2 and 4<->5 swapped) in .msh and .inp.
Status write_cells(const std::string& path, const CellMesh& mesh);

// Runs `write` on a temporary file in the folder of `path` and renames it onto
// `path` when `write` succeeded and the stream is good; otherwise removes it.
// A `path` that is a device or a pipe (/dev/null, /dev/stdout) is written to
// directly and never replaced; a pipe no process reads from is an error.
Status write_atomically(const std::string& path, const std::function<Status(std::ostream&)>& write);

// Installs handlers for SIGINT, SIGTERM and SIGHUP that remove the temporaries
// write_atomically is writing, then end the process by the same signal: an
// interrupted run leaves neither a partial file nor a temporary (SIGKILL cannot
// be caught: it may leave the hidden temporary, never a partial target).
void remove_temporaries_on_signals();

}  // namespace hexsort
