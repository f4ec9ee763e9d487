// A self-contained HTML document builder for the reports: headings, paragraphs, notes ("not
// run"), tables, inline SVG plots and images as base64 PNG data URIs, with an inline style sheet.
// Nothing in the output refers to an outside resource: no <link>, no <script src>, no URL.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace plantnerf::eval {

// Escapes &, <, >, " and ' for HTML text and attribute values.
std::string HtmlEscape(std::string_view text);

// Standard base64 (RFC 4648, with '=' padding) of `bytes`.
std::string Base64Encode(std::string_view bytes);

// "data:image/png;base64,…" of PNG bytes.
std::string PngDataUri(std::string_view png_bytes);

// Loads an image file (any format OpenCV reads; 8/16-bit or float, 1/3/4 channels) and encodes
// it as 8-bit PNG bytes, downscaled (area) to at most `max_width` px wide. Returns nullopt and
// writes why to `error` (if not null) when the file is missing or cannot be decoded.
std::optional<std::string> LoadImageAsPng(const std::filesystem::path& path, int max_width,
                                          std::string* error = nullptr);

// One image of a figure row.
struct Figure {
  std::string png;      // PNG bytes (empty: a "missing" placeholder with `caption`)
  std::string caption;  // text under the image
};

// Builds one HTML page. Text arguments are escaped; Svg() and RawHtml() are inserted as they are.
class HtmlDocument {
 public:
  // A page with `title` as <title> and top heading.
  explicit HtmlDocument(std::string title);

  // <h2> (level 2) or <h3> (level 3) with an anchor id made from the text.
  void Heading(int level, std::string_view text);
  // A paragraph of plain text.
  void Paragraph(std::string_view text);
  // A grey note box, e.g. "not run: model/train_summary.json is missing".
  void Note(std::string_view text);
  // A table; every row should have header.size() cells (short rows are padded).
  void Table(const std::vector<std::string>& header,
             const std::vector<std::vector<std::string>>& rows);
  // Key/value table of two columns.
  void KeyValues(const std::vector<std::pair<std::string, std::string>>& items);
  // An inline <svg> plot (from svg_plot.h).
  void Svg(std::string svg);
  // A row of images, each a data URI with a caption.
  void Figures(const std::vector<Figure>& figures);
  // Preformatted text (escaped).
  void Pre(std::string_view text);
  // Raw HTML, inserted as is (the caller guarantees it is self-contained).
  void RawHtml(std::string_view html);

  // The complete document.
  std::string Finish() const;
  // <img> elements so far.
  int images() const { return images_; }
  // SVG plots so far.
  int plots() const { return plots_; }

 private:
  std::string title_;
  std::string body_;
  int images_ = 0;
  int plots_ = 0;
};

}  // namespace plantnerf::eval
