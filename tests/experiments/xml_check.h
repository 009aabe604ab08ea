// A strict well-formedness check for the XML (SVG) the experiments write:
// one root element, matched tags, quoted attributes without '<', entities
// from the predefined set or numeric. Returns "" when well formed, else the
// first problem with its byte offset.
#ifndef CROWDRL_TESTS_EXPERIMENTS_XML_CHECK_H_
#define CROWDRL_TESTS_EXPERIMENTS_XML_CHECK_H_

#include <cctype>
#include <string>
#include <vector>

namespace crowdrl::testing {

inline std::string CheckEntities(const std::string& s, size_t begin, size_t end) {
  for (size_t i = begin; i < end; ++i) {
    if (s[i] != '&') continue;
    const size_t semi = s.find(';', i);
    if (semi == std::string::npos || semi > end) return "unterminated entity at " + std::to_string(i);
    const std::string name = s.substr(i + 1, semi - i - 1);
    if (name != "amp" && name != "lt" && name != "gt" && name != "quot" && name != "apos" &&
        !(name.size() > 1 && name[0] == '#')) {
      return "unknown entity &" + name + "; at " + std::to_string(i);
    }
  }
  return "";
}

inline std::string CheckXml(const std::string& s) {
  std::vector<std::string> stack;
  size_t i = 0;
  int roots = 0;
  if (s.rfind("<?xml", 0) == 0) {
    i = s.find("?>");
    if (i == std::string::npos) return "unterminated XML declaration";
    i += 2;
  }
  while (i < s.size()) {
    const size_t lt = s.find('<', i);
    const size_t text_end = lt == std::string::npos ? s.size() : lt;
    if (stack.empty()) {
      for (size_t k = i; k < text_end; ++k) {
        if (!std::isspace(static_cast<unsigned char>(s[k]))) {
          return "text outside the root at " + std::to_string(k);
        }
      }
    } else if (std::string e = CheckEntities(s, i, text_end); !e.empty()) {
      return e;
    }
    if (lt == std::string::npos) break;
    if (s.compare(lt, 4, "<!--") == 0) {
      const size_t end = s.find("-->", lt);
      if (end == std::string::npos) return "unterminated comment";
      i = end + 3;
      continue;
    }
    // Find the tag's end, skipping quoted attribute values.
    size_t k = lt + 1;
    char quote = 0;
    for (; k < s.size(); ++k) {
      if (quote != 0) {
        if (s[k] == quote) quote = 0;
        else if (s[k] == '<') return "'<' in an attribute value at " + std::to_string(k);
      } else if (s[k] == '"' || s[k] == '\'') {
        quote = s[k];
      } else if (s[k] == '>') {
        break;
      }
    }
    if (k >= s.size()) return "unterminated tag at " + std::to_string(lt);
    std::string tag = s.substr(lt + 1, k - lt - 1);
    if (std::string e = CheckEntities(s, lt, k); !e.empty()) return e;
    if (!tag.empty() && tag[0] == '/') {
      const std::string name = tag.substr(1);
      if (stack.empty() || stack.back() != name) {
        return "closing </" + name + "> does not match at " + std::to_string(lt);
      }
      stack.pop_back();
    } else {
      const bool self_closing = !tag.empty() && tag.back() == '/';
      size_t n = 0;
      while (n < tag.size() && !std::isspace(static_cast<unsigned char>(tag[n])) && tag[n] != '/') ++n;
      const std::string name = tag.substr(0, n);
      if (name.empty() || !(std::isalpha(static_cast<unsigned char>(name[0])))) {
        return "bad tag name at " + std::to_string(lt);
      }
      // Attributes: name="value" pairs.
      size_t a = n;
      while (a < tag.size()) {
        while (a < tag.size() && (std::isspace(static_cast<unsigned char>(tag[a])) || tag[a] == '/')) ++a;
        if (a >= tag.size()) break;
        const size_t eq = tag.find('=', a);
        if (eq == std::string::npos || eq + 1 >= tag.size() ||
            (tag[eq + 1] != '"' && tag[eq + 1] != '\'')) {
          return "attribute without a quoted value in <" + name + "> at " + std::to_string(lt);
        }
        const size_t close = tag.find(tag[eq + 1], eq + 2);
        if (close == std::string::npos) return "unterminated attribute at " + std::to_string(lt);
        a = close + 1;
      }
      if (stack.empty()) ++roots;
      if (roots > 1) return "a second root element at " + std::to_string(lt);
      if (!self_closing) stack.push_back(name);
    }
    i = k + 1;
  }
  if (!stack.empty()) return "unclosed <" + stack.back() + ">";
  if (roots != 1) return "no root element";
  return "";
}

}  // namespace crowdrl::testing

#endif  // CROWDRL_TESTS_EXPERIMENTS_XML_CHECK_H_
