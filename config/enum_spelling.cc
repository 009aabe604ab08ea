#include "config/enum_spelling.h"

#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_join.h"
#include "google/protobuf/io/tokenizer.h"
#include "google/protobuf/io/zero_copy_stream_impl_lite.h"

namespace crowdrl {
namespace {

namespace pb = ::google::protobuf;
using Tokenizer = pb::io::Tokenizer;

// Tokenizer errors end the rewrite; protobuf's parser reports them.
class SilentErrors final : public pb::io::ErrorCollector {
 public:
  void AddError(int, pb::io::ColumnNumber, const std::string&) override { failed = true; }
  bool failed = false;
};

// Byte offsets of (line, column) as protobuf's tokenizer counts them: bytes,
// with a tab advancing to the next multiple of 8.
class Positions {
 public:
  explicit Positions(absl::string_view text) : text_(text) {
    line_starts_.push_back(0);
    for (size_t i = 0; i < text.size(); ++i) {
      if (text[i] == '\n') line_starts_.push_back(i + 1);
    }
  }
  size_t Offset(int line, int column) const {
    size_t at = line_starts_[static_cast<size_t>(line)];
    for (int col = 0; col < column && at < text_.size(); ++at) {
      col = text_[at] == '\t' ? col + 8 - col % 8 : col + 1;
    }
    return at;
  }

 private:
  absl::string_view text_;
  std::vector<size_t> line_starts_;
};

struct Replacement {
  size_t offset;
  size_t length;
  std::string text;
};

// One pass over the tokens, following message nesting far enough to know
// which field each value belongs to.
class Rewriter {
 public:
  Rewriter(absl::string_view text, const pb::Descriptor* root, absl::string_view source)
      : text_(text),
        source_(source),
        input_(text.data(), static_cast<int>(text.size())),
        tokens_(&input_, &errors_),
        positions_(text) {
    tokens_.set_allow_f_after_float(true);
    tokens_.set_comment_style(Tokenizer::SH_COMMENT_STYLE);
    tokens_.set_require_space_after_number(false);
    tokens_.set_allow_multiline_strings(true);
    scopes_.push_back({root, ""});
  }

  absl::StatusOr<std::string> Run() {
    Next();
    while (!Done()) {
      const absl::Status s = Field();
      if (!s.ok()) return s;
    }
    std::string out(text_);
    for (auto it = replacements_.rbegin(); it != replacements_.rend(); ++it) {
      out.replace(it->offset, it->length, it->text);
    }
    return out;
  }

 private:
  struct Scope {
    const pb::Descriptor* type;  // null inside something not followed
    std::string path;            // "env.humans"
  };

  bool Done() { return stopped_ || tokens_.current().type == Tokenizer::TYPE_END; }
  void Next() {
    if (!tokens_.Next() || errors_.failed) stopped_ = true;
  }
  bool At(absl::string_view symbol) {
    return !stopped_ && tokens_.current().type == Tokenizer::TYPE_SYMBOL &&
           tokens_.current().text == symbol;
  }

  // One `name: value`, `name { ... }`, a closing brace or a separator.
  absl::Status Field() {
    if (At("}") || At(">")) {
      if (scopes_.size() == 1) {
        stopped_ = true;  // unbalanced: protobuf says so
        return absl::OkStatus();
      }
      scopes_.pop_back();
      Next();
      return absl::OkStatus();
    }
    if (At(";") || At(",")) {
      Next();
      return absl::OkStatus();
    }
    if (tokens_.current().type != Tokenizer::TYPE_IDENTIFIER) {
      stopped_ = true;  // an extension, Any, or a syntax error
      return absl::OkStatus();
    }
    const Scope& scope = scopes_.back();
    const pb::FieldDescriptor* field =
        scope.type == nullptr ? nullptr : scope.type->FindFieldByName(tokens_.current().text);
    const std::string path = scope.path.empty()
                                 ? tokens_.current().text
                                 : absl::StrCat(scope.path, ".", tokens_.current().text);
    Next();
    if (At(":")) Next();
    if (At("{") || At("<")) {
      scopes_.push_back({field != nullptr ? field->message_type() : nullptr, path});
      Next();
      return absl::OkStatus();
    }
    if (At("[")) {
      Next();
      while (!Done() && !At("]")) {
        if (At("{") || At("<")) {
          stopped_ = true;  // a list of messages: not in this schema
          return absl::OkStatus();
        }
        if (At(",")) {
          Next();
          continue;
        }
        const absl::Status s = Value(field, path);
        if (!s.ok()) return s;
      }
      Next();
      return absl::OkStatus();
    }
    return Value(field, path);
  }

  // A scalar value; an enum field's spelling is queued for replacement.
  absl::Status Value(const pb::FieldDescriptor* field, const std::string& path) {
    if (At("-")) Next();
    if (Done()) return absl::OkStatus();
    const Tokenizer::Token& t = tokens_.current();
    if (field != nullptr && field->cpp_type() == pb::FieldDescriptor::CPPTYPE_ENUM &&
        (t.type == Tokenizer::TYPE_STRING || t.type == Tokenizer::TYPE_IDENTIFIER)) {
      std::string spelling = t.text;
      if (t.type == Tokenizer::TYPE_STRING) Tokenizer::ParseString(t.text, &spelling);
      const pb::EnumValueDescriptor* v = FindEnumSpelling(field->enum_type(), spelling);
      if (v == nullptr) {
        return absl::InvalidArgumentError(absl::StrCat(
            source_, ":", t.line + 1, ":", t.column + 1, ": ", path, " must be one of ",
            EnumSpellings(field->enum_type()), ", got \"", spelling, "\""));
      }
      if (v->name() != t.text) {
        std::string name = v->name();
        if (name.size() < t.text.size()) name.append(t.text.size() - name.size(), ' ');
        replacements_.push_back(
            {positions_.Offset(t.line, t.column), t.text.size(), std::move(name)});
      }
    }
    Next();
    return absl::OkStatus();
  }

  absl::string_view text_;
  std::string source_;
  SilentErrors errors_;
  pb::io::ArrayInputStream input_;
  Tokenizer tokens_;
  Positions positions_;
  std::vector<Scope> scopes_;
  std::vector<Replacement> replacements_;
  bool stopped_ = false;
};

}  // namespace

const pb::EnumValueDescriptor* FindEnumSpelling(const pb::EnumDescriptor* type,
                                                absl::string_view text) {
  for (int i = 0; i < type->value_count(); ++i) {
    const pb::EnumValueDescriptor* v = type->value(i);
    if (v->name() == text) return v;
    if (v->number() != 0 && absl::AsciiStrToLower(v->name()) == text) return v;
  }
  return nullptr;
}

std::string EnumSpellings(const pb::EnumDescriptor* type) {
  std::vector<std::string> names;
  for (int i = 0; i < type->value_count(); ++i) {
    if (type->value(i)->number() != 0) {
      names.push_back(absl::AsciiStrToLower(type->value(i)->name()));
    }
  }
  return absl::StrJoin(names, ", ");
}

bool IsSpecifiedEnum(const pb::EnumDescriptor* type, int number) {
  return number != 0 && type->FindValueByNumber(number) != nullptr;
}

absl::StatusOr<std::string> RewriteEnumSpellings(absl::string_view text, const pb::Descriptor* root,
                                                 absl::string_view source) {
  return Rewriter(text, root, source).Run();
}

}  // namespace crowdrl
