#pragma once
/// @file eval/escape.hpp
/// Labels (dataset and variant names, which users choose) made safe inside report tables.
///
///   LaTeX: \ -> \textbackslash{}, ~ -> \textasciitilde{}, ^ -> \textasciicircum{},
///          _ % & # $ { } -> \_ \% \& \# \$ \{ \}, line breaks -> spaces; nothing else changes,
///          so a label can neither break the tabular nor run commands.
///   Markdown table cell: | -> \|, line breaks -> spaces.
///   CSV:   a field holding , " or a line break is quoted, its quotes doubled ("a,b" -> "\"a,b\"").

#include <string>
#include <string_view>

namespace synthrl {

/// `text` as literal LaTeX text.
inline std::string latex_escape(std::string_view text) {
  std::string out;
  for (char c : text) {
    if (c == '\\')
      out += "\\textbackslash{}";
    else if (c == '~')
      out += "\\textasciitilde{}";
    else if (c == '^')
      out += "\\textasciicircum{}";
    else if (std::string_view("_%&#${}").find(c) != std::string_view::npos)
      out += {'\\', c};
    else
      out += c == '\n' || c == '\r' ? ' ' : c;
  }
  return out;
}

/// `text` inside one cell of a markdown table.
inline std::string markdown_cell(std::string_view text) {
  std::string out;
  for (char c : text)
    out += c == '|' ? std::string("\\|") : std::string(1, c == '\n' || c == '\r' ? ' ' : c);
  return out;
}

/// `text` as one CSV field.
inline std::string csv_field(std::string_view text) {
  if (text.find_first_of(",\"\n\r") == std::string_view::npos) return std::string(text);
  std::string out = "\"";
  for (char c : text) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

}  // namespace synthrl
