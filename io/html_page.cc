#include "io/html_page.h"

#include <fstream>
#include <sstream>

#include "io/markdown_html.h"

namespace rigcal {

namespace {

std::string InlineSvg(const std::string& path, const std::string& prefix) {
  std::ifstream f(path);
  if (!f) return "";
  std::stringstream ss;
  ss << f.rdbuf();
  std::string s = ss.str();
  const size_t start = s.find("<svg");
  if (start == std::string::npos) return "";
  s = s.substr(start);
  for (const std::string& from : {std::string("id='"), std::string("href='#"), std::string("url(#")}) {
    const std::string to = from + prefix;
    for (size_t p = s.find(from); p != std::string::npos; p = s.find(from, p + to.size())) s.replace(p, from.size(), to);
  }
  return s;
}

const char kStyle[] =
    "body{font-family:sans-serif;max-width:1100px;margin:1em auto;padding:0 1em;color:#222}"
    "section#verdict{border:3px solid;padding:0.5em 1em;border-radius:6px}"
    "section#verdict.passed{border-color:#2a8a2a;background:#eef8ee}section#verdict.failed{border-color:#b03030;background:#fbeeee}"
    "figure{margin:1.5em 0}figure svg{max-width:100%;height:auto;display:block}figcaption{color:#555}"
    "table{border-collapse:collapse;margin:0.5em 0}td,th{border:1px solid #ccc;padding:2px 6px;font-size:90%}"
    "pre{background:#f4f4f4;padding:0.5em;overflow-x:auto}";

}  // namespace

std::string HtmlDocument(const std::string& title, const std::string& body) {
  return "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>" + EscapeHtml(title) + "</title>\n<style>" +
         kStyle + "</style>\n</head>\n<body>\n" + body + "</body>\n</html>\n";
}

std::string FiguresHtml(const std::vector<HtmlFigure>& figures) {
  std::ostringstream o;
  int n = 0;
  for (const HtmlFigure& f : figures) {
    const std::string svg = InlineSvg(f.svg_file, "p" + std::to_string(n++) + "_");
    if (svg.empty()) continue;
    o << "<figure id=\"" << EscapeHtml(f.id) << "\" class=\"plot\">\n" << svg << "\n<figcaption>" << EscapeHtml(f.caption)
      << "</figcaption>\n</figure>\n";
  }
  return o.str();
}

}  // namespace rigcal
