#include "core/eval/html_writer.h"

#include <fmt/format.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cctype>

namespace plantnerf::eval {
namespace {

constexpr const char* kStyle =
    "body{font-family:DejaVu Sans,Arial,sans-serif;margin:24px auto;max-width:1180px;"
    "color:#222;line-height:1.4}"
    "h1{font-size:24px;border-bottom:2px solid #333;padding-bottom:4px}"
    "h2{font-size:19px;margin-top:28px;border-bottom:1px solid #bbb}"
    "h3{font-size:15px;margin-top:18px}"
    "table{border-collapse:collapse;margin:8px 0;font-size:13px}"
    "th,td{border:1px solid #ccc;padding:3px 8px;text-align:right}"
    "th{background:#f0f0f0}td:first-child,th:first-child{text-align:left}"
    ".note{background:#f4f4f4;border-left:4px solid #aaa;padding:6px 10px;color:#555;"
    "font-size:13px;margin:6px 0}"
    ".figs{display:flex;flex-wrap:wrap;gap:10px;margin:8px 0}"
    ".fig{text-align:center;font-size:12px;color:#444}"
    ".fig img{display:block;max-width:100%;border:1px solid #ddd}"
    ".missing{width:160px;height:120px;background:#eee;display:flex;align-items:center;"
    "justify-content:center;color:#888}"
    "svg.plot{margin:6px 10px 6px 0;border:1px solid #eee}"
    "pre{background:#f8f8f8;padding:8px;font-size:12px;overflow-x:auto}";

std::string Anchor(std::string_view text) {
  std::string id;
  for (char c : text) {
    if (std::isalnum(static_cast<unsigned char>(c))) {
      id += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    } else if (!id.empty() && id.back() != '-') {
      id += '-';
    }
  }
  while (!id.empty() && id.back() == '-') id.pop_back();
  return id.empty() ? "section" : id;
}

}  // namespace

std::string HtmlEscape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string Base64Encode(std::string_view bytes) {
  static constexpr char kTable[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const uint32_t v = (static_cast<uint8_t>(bytes[i]) << 16) |
                       (static_cast<uint8_t>(bytes[i + 1]) << 8) | static_cast<uint8_t>(bytes[i + 2]);
    out += kTable[(v >> 18) & 63];
    out += kTable[(v >> 12) & 63];
    out += kTable[(v >> 6) & 63];
    out += kTable[v & 63];
  }
  const size_t rest = bytes.size() - i;
  if (rest == 1) {
    const uint32_t v = static_cast<uint8_t>(bytes[i]) << 16;
    out += kTable[(v >> 18) & 63];
    out += kTable[(v >> 12) & 63];
    out += "==";
  } else if (rest == 2) {
    const uint32_t v = (static_cast<uint8_t>(bytes[i]) << 16) | (static_cast<uint8_t>(bytes[i + 1]) << 8);
    out += kTable[(v >> 18) & 63];
    out += kTable[(v >> 12) & 63];
    out += kTable[(v >> 6) & 63];
    out += '=';
  }
  return out;
}

std::string PngDataUri(std::string_view png_bytes) {
  return "data:image/png;base64," + Base64Encode(png_bytes);
}

std::optional<std::string> LoadImageAsPng(const std::filesystem::path& path, int max_width,
                                          std::string* error) {
  auto fail = [&](const std::string& why) -> std::optional<std::string> {
    if (error) *error = why;
    return std::nullopt;
  };
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return fail(path.string() + " is missing");
  cv::Mat image;
  try {
    image = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    return fail(path.string() + ": cannot decode (" + e.what() + ")");
  }
  if (image.empty()) return fail(path.string() + ": cannot decode the image");
  if (image.depth() != CV_8U) {
    cv::Mat converted;
    if (image.depth() == CV_16U) {
      image.convertTo(converted, CV_8U, 255.0 / 65535.0);
    } else {
      image.convertTo(converted, CV_8U, 255.0);  // float images are in [0, 1]
    }
    image = converted;
  }
  if (max_width > 0 && image.cols > max_width) {
    const int h = std::max(1, static_cast<int>(std::lround(double(image.rows) * max_width / image.cols)));
    cv::Mat small;
    cv::resize(image, small, cv::Size(max_width, h), 0, 0, cv::INTER_AREA);
    image = small;
  }
  std::vector<uchar> buffer;
  if (!cv::imencode(".png", image, buffer)) return fail(path.string() + ": PNG encoding failed");
  return std::string(buffer.begin(), buffer.end());
}

HtmlDocument::HtmlDocument(std::string title) : title_(std::move(title)) {}

void HtmlDocument::Heading(int level, std::string_view text) {
  const int l = std::clamp(level, 2, 4);
  body_ += fmt::format("<h{0} id=\"{1}\">{2}</h{0}>\n", l, Anchor(text), HtmlEscape(text));
}

void HtmlDocument::Paragraph(std::string_view text) {
  body_ += "<p>" + HtmlEscape(text) + "</p>\n";
}

void HtmlDocument::Note(std::string_view text) {
  body_ += "<div class=\"note\">" + HtmlEscape(text) + "</div>\n";
}

void HtmlDocument::Table(const std::vector<std::string>& header,
                         const std::vector<std::vector<std::string>>& rows) {
  std::string t = "<table><thead><tr>";
  for (const auto& h : header) t += "<th>" + HtmlEscape(h) + "</th>";
  t += "</tr></thead><tbody>\n";
  for (const auto& row : rows) {
    t += "<tr>";
    for (size_t i = 0; i < std::max(row.size(), header.size()); ++i) {
      t += "<td>" + (i < row.size() ? HtmlEscape(row[i]) : std::string()) + "</td>";
    }
    t += "</tr>\n";
  }
  t += "</tbody></table>\n";
  body_ += t;
}

void HtmlDocument::KeyValues(const std::vector<std::pair<std::string, std::string>>& items) {
  std::vector<std::vector<std::string>> rows;
  for (const auto& [k, v] : items) rows.push_back({k, v});
  Table({"", ""}, rows);
}

void HtmlDocument::Svg(std::string svg) {
  body_ += svg;
  body_ += "\n";
  ++plots_;
}

void HtmlDocument::Figures(const std::vector<Figure>& figures) {
  body_ += "<div class=\"figs\">";
  for (const Figure& f : figures) {
    body_ += "<div class=\"fig\">";
    if (f.png.empty()) {
      body_ += "<div class=\"missing\">missing</div>";
    } else {
      body_ += "<img src=\"" + PngDataUri(f.png) + "\" alt=\"" + HtmlEscape(f.caption) + "\">";
      ++images_;
    }
    body_ += HtmlEscape(f.caption) + "</div>";
  }
  body_ += "</div>\n";
}

void HtmlDocument::Pre(std::string_view text) {
  body_ += "<pre>" + HtmlEscape(text) + "</pre>\n";
}

void HtmlDocument::RawHtml(std::string_view html) { body_ += html; }

std::string HtmlDocument::Finish() const {
  return "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>" +
         HtmlEscape(title_) + "</title>\n<style>" + kStyle + "</style>\n</head>\n<body>\n<h1>" +
         HtmlEscape(title_) + "</h1>\n" + body_ + "</body>\n</html>\n";
}

}  // namespace plantnerf::eval
