// Fast lossless PNG encoding for the frames of a capture (render, import bigbird). A capture is
// hundreds of frames; OpenCV's encoder tries every PNG filter on every row, which costs twice the whole
// render. One filter (Sub) with run-length matching (what zlib's level 1 with Z_RLE does) is as small
// within ~10% at half the time; our own deflate of exactly those symbols (png_writer.cc) finds the runs
// of the frames' background eight bytes at a time, where zlib walks them byte by byte.
#pragma once

#include <filesystem>
#include <opencv2/core.hpp>
#include <string>

namespace gf {

/// CV_8UC1, CV_8UC3 (BGR) or CV_16UC1 as PNG bytes. @throws Error for other types.
std::string EncodePngFast(const cv::Mat& image);

/// EncodePngFast, written atomically.
void WritePngFast(const std::filesystem::path& file, const cv::Mat& image);

/// EncodePngFast, written straight to `file`, which lies inside a StagingDir (core/atomic_file.h): the
/// folder is committed whole, so a file of its own needs no temporary and rename (four system calls of
/// the 4,100 files a box's render, segment and labels write). @throws Error when it cannot be written.
void WritePngStaged(const std::filesystem::path& file, const cv::Mat& image);

}  // namespace gf
