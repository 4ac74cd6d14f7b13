#include "io/markdown_html.h"

#include <algorithm>
#include <sstream>
#include <vector>

namespace rigcal {

namespace {

// `code` and **bold** inside a line, the rest escaped.
std::string Inline(const std::string& s) {
  std::string out;
  bool code = false, bold = false;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '`') {
      out += code ? "</code>" : "<code>";
      code = !code;
    } else if (!code && s.compare(i, 2, "**") == 0) {
      out += bold ? "</b>" : "<b>";
      bold = !bold;
      ++i;
    } else {
      out += EscapeHtml(std::string(1, s[i]));
    }
  }
  if (code) out += "</code>";
  if (bold) out += "</b>";
  return out;
}

std::vector<std::string> Cells(const std::string& line) {
  std::vector<std::string> cells;
  std::string cur;
  bool code = false;
  for (size_t i = 1; i < line.size(); ++i) {  // after the leading '|'
    if (line[i] == '`') code = !code;
    if (line[i] == '|' && !code && !(i > 0 && line[i - 1] == '\\')) {
      cells.push_back(cur);
      cur.clear();
    } else {
      cur += line[i];
    }
  }
  if (cur.find_first_not_of(' ') != std::string::npos) cells.push_back(cur);
  for (auto& c : cells) {
    const size_t a = c.find_first_not_of(' '), b = c.find_last_not_of(' ');
    c = a == std::string::npos ? "" : c.substr(a, b - a + 1);
  }
  return cells;
}

bool IsSeparator(const std::string& line) { return line.size() > 1 && line[0] == '|' && line.find_first_not_of("|-: ") == std::string::npos; }

}  // namespace

std::string EscapeHtml(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string MarkdownToHtml(const std::string& markdown) {
  std::vector<std::string> lines;
  std::istringstream in(markdown);
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  std::ostringstream out;
  std::string paragraph;
  auto flush = [&] {
    if (!paragraph.empty()) out << "<p>" << Inline(paragraph) << "</p>\n";
    paragraph.clear();
  };
  for (size_t i = 0; i < lines.size(); ++i) {
    const std::string& l = lines[i];
    if (l.rfind("```", 0) == 0) {
      flush();
      out << "<pre>";
      for (++i; i < lines.size() && lines[i].rfind("```", 0) != 0; ++i) out << EscapeHtml(lines[i]) << "\n";
      out << "</pre>\n";
    } else if (l.rfind("#", 0) == 0) {
      flush();
      const size_t level = std::min<size_t>(l.find_first_not_of('#'), 6);
      const std::string text = l.substr(std::min(l.size(), level + 1));
      out << "<h" << level << ">" << Inline(text) << "</h" << level << ">\n";
    } else if (l.rfind("|", 0) == 0) {
      flush();
      out << "<table>\n";
      bool header = i + 1 < lines.size() && IsSeparator(lines[i + 1]);
      for (; i < lines.size() && lines[i].rfind("|", 0) == 0; ++i) {
        if (IsSeparator(lines[i])) continue;
        out << "<tr>";
        for (const auto& c : Cells(lines[i])) out << (header ? "<th>" : "<td>") << Inline(c) << (header ? "</th>" : "</td>");
        out << "</tr>\n";
        header = false;
      }
      --i;
      out << "</table>\n";
    } else if (l.rfind("- ", 0) == 0) {
      flush();
      out << "<ul>\n";
      for (; i < lines.size() && (lines[i].rfind("- ", 0) == 0 || lines[i].rfind("  ", 0) == 0); ++i) {
        if (lines[i].rfind("- ", 0) == 0) {
          out << "<li>" << Inline(lines[i].substr(2));
        } else {
          out << " " << Inline(lines[i].substr(2));
        }
        if (i + 1 >= lines.size() || lines[i + 1].rfind("  ", 0) != 0) out << "</li>\n";
      }
      --i;
      out << "</ul>\n";
    } else if (l.find_first_not_of(' ') == std::string::npos || l == "---") {
      flush();
      if (l == "---") out << "<hr>\n";
    } else {
      paragraph += (paragraph.empty() ? "" : " ") + l;
    }
  }
  flush();
  return out.str();
}

}  // namespace rigcal
