#include "dustdome/preview/show_edit.h"

#include "dustdome/base/atomic_file.h"
#include "dustdome/base/error.h"

#include <yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <optional>

namespace dustdome::preview {

namespace {

// A loaded libyaml document with byte offsets for its marks. libyaml counts columns (and its
// index) in characters, so offsets are computed from line starts and a UTF-8 walk of the line.
class Document {
public:
    Document(std::string_view text, const std::string& file) : m_text(text), m_file(file) {
        yaml_parser_t parser;
        yaml_parser_initialize(&parser);
        yaml_parser_set_input_string(&parser, reinterpret_cast<const unsigned char*>(text.data()),
                                     text.size());
        if (!yaml_parser_load(&parser, &m_doc)) {
            const SourceLocation where{file, int(parser.problem_mark.line) + 1,
                                       int(parser.problem_mark.column) + 1};
            const std::string problem = parser.problem ? parser.problem : "unreadable YAML";
            yaml_parser_delete(&parser);
            throw InputError(where, problem);
        }
        yaml_parser_delete(&parser);
        m_lineStarts.push_back(0);
        for (std::size_t i = 0; i < text.size(); ++i)
            if (text[i] == '\n') m_lineStarts.push_back(i + 1);
    }
    ~Document() { yaml_document_delete(&m_doc); }
    Document(const Document&) = delete;
    Document& operator=(const Document&) = delete;

    yaml_node_t* root() { return yaml_document_get_root_node(&m_doc); }
    yaml_node_t* node(int index) { return yaml_document_get_node(&m_doc, index); }

    std::size_t offset(const yaml_mark_t& m) const {
        if (m.line >= m_lineStarts.size()) return m_text.size();
        std::size_t i = m_lineStarts[m.line];
        for (std::size_t c = 0; c < m.column && i < m_text.size(); ++c) {
            ++i;  // skip the continuation bytes of a UTF-8 sequence
            while (i < m_text.size() && (static_cast<unsigned char>(m_text[i]) & 0xC0) == 0x80) ++i;
        }
        return i;
    }
    std::size_t lineStart(std::size_t offset) const {
        const auto it = std::upper_bound(m_lineStarts.begin(), m_lineStarts.end(), offset);
        return *(it - 1);
    }
    // The offset just past the end of the line holding `offset` (past its '\n'), or the end.
    std::size_t nextLine(std::size_t offset) const {
        const std::size_t nl = m_text.find('\n', offset);
        return nl == std::string_view::npos ? m_text.size() : nl + 1;
    }

    SourceLocation where(const yaml_node_t* n) const {
        return {m_file, int(n->start_mark.line) + 1, int(n->start_mark.column) + 1};
    }

    std::string_view scalar(const yaml_node_t* n) const {
        if (!n || n->type != YAML_SCALAR_NODE) return {};
        return {reinterpret_cast<const char*>(n->data.scalar.value), n->data.scalar.length};
    }

    struct Pair {
        yaml_node_t* key = nullptr;
        yaml_node_t* value = nullptr;
    };
    std::vector<Pair> pairs(const yaml_node_t* map) {
        std::vector<Pair> out;
        if (!map || map->type != YAML_MAPPING_NODE) return out;
        for (yaml_node_pair_t* p = map->data.mapping.pairs.start; p < map->data.mapping.pairs.top;
             ++p)
            out.push_back({node(p->key), node(p->value)});
        return out;
    }
    Pair find(const yaml_node_t* map, std::string_view key) {
        for (const Pair& p : pairs(map))
            if (scalar(p.key) == key) return p;
        return {};
    }
    std::vector<yaml_node_t*> items(const yaml_node_t* seq) {
        std::vector<yaml_node_t*> out;
        if (!seq || seq->type != YAML_SEQUENCE_NODE) return out;
        for (yaml_node_item_t* i = seq->data.sequence.items.start; i < seq->data.sequence.items.top;
             ++i)
            out.push_back(node(*i));
        return out;
    }

    static bool isBlock(const yaml_node_t* n) {
        if (n->type == YAML_SEQUENCE_NODE)
            return n->data.sequence.style != YAML_FLOW_SEQUENCE_STYLE;
        if (n->type == YAML_MAPPING_NODE) return n->data.mapping.style != YAML_FLOW_MAPPING_STYLE;
        return false;
    }

    // Where a node's own text ends. A block collection's end mark lies at the next token (past
    // comments and blank lines), so its end is that of its last leaf.
    std::size_t contentEnd(const yaml_node_t* n) {
        if (!isBlock(n)) return offset(n->end_mark);
        if (n->type == YAML_SEQUENCE_NODE) {
            const auto it = items(n);
            return it.empty() ? offset(n->start_mark) : contentEnd(it.back());
        }
        const auto ps = pairs(n);
        return ps.empty() ? offset(n->start_mark) : contentEnd(ps.back().value);
    }

    std::string_view text() const { return m_text; }
    const std::string& file() const { return m_file; }

private:
    std::string_view m_text;
    std::string m_file;
    yaml_document_t m_doc{};
    std::vector<std::size_t> m_lineStarts;
};

struct Edit {
    std::size_t offset = 0;
    std::size_t length = 0;  // bytes replaced
    std::string text;
};

// Seven significant digits: 1e-7 relative, far below what a viewport flight can aim.
std::string number(double v) {
    if (std::abs(v) < 5e-8) v = 0.0;  // no "-0" or "1e-17" from a rounded rotation
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.7g", v);
    return buf;
}
std::string vec3Text(const glm::dvec3& v) {
    return "[" + number(v.x) + ", " + number(v.y) + ", " + number(v.z) + "]";
}
std::string quatText(const glm::dquat& q) {
    return "{w: " + number(q.w) + ", x: " + number(q.x) + ", y: " + number(q.y) +
           ", z: " + number(q.z) + "}";
}
std::string keyText(std::int64_t frame, const std::string& value) {
    return "{frame: " + std::to_string(frame) + ", value: " + value + "}";
}

std::optional<double> parseNumber(std::string_view s) {
    const std::string str(s);
    char* end = nullptr;
    const double v = std::strtod(str.c_str(), &end);
    if (str.empty() || end != str.c_str() + str.size()) return std::nullopt;
    return v;
}

// A key item's time in seconds (t: or frame:), if it has one.
std::optional<double> keySeconds(Document& d, const yaml_node_t* item, double fps) {
    if (const auto t = d.find(item, "t"); t.value) return parseNumber(d.scalar(t.value));
    if (const auto f = d.find(item, "frame"); f.value) {
        const auto v = parseNumber(d.scalar(f.value));
        if (v) return *v / fps;
    }
    return std::nullopt;
}

class CameraEditor {
public:
    CameraEditor(Document& d, const scene::ShowInfo& info, std::int64_t frame)
        : m_d(d), m_info(info), m_frame(frame) {}

    void field(yaml_node_t* camera, std::string_view name, const std::string& value,
               const std::string& defaultValue) {
        const Document::Pair p = m_d.find(camera, name);
        if (!p.value) return addField(camera, name, value, defaultValue);
        yaml_node_t* v = p.value;
        if (v->type == YAML_MAPPING_NODE && m_d.find(v, "keys").value)
            return addKey(m_d.find(v, "keys").value, name, value);
        convertConstant(camera, p, name, value);
    }

    std::vector<Edit>& edits() { return m_edits; }

private:
    std::string keyLine(const std::string& value) const { return keyText(m_frame, value); }

    // Two keys in time order: the old value at the first frame, the new one at this frame.
    std::pair<std::string, std::string> twoKeys(const std::string& oldValue,
                                                const std::string& value) const {
        std::string a = keyText(m_info.firstFrame, oldValue), b = keyLine(value);
        if (m_frame < m_info.firstFrame) std::swap(a, b);
        return {a, b};
    }

    void addField(yaml_node_t* camera, std::string_view name, const std::string& value,
                  const std::string& defaultValue) {
        const auto ps = m_d.pairs(camera);
        if (!Document::isBlock(camera)) {
            // A flow-style section `camera: {...}` gets a new pair after its last one, on the
            // same line, so that the rest of the text (a closing brace on its own line, a
            // comment after it) stays as it was.
            std::string pair = ", " + std::string(name) + ": ";
            if (m_frame == m_info.firstFrame) {
                pair += value;
            } else {
                const auto [a, b] = twoKeys(defaultValue, value);
                pair += "{keys: [" + a + ", " + b + "]}";
            }
            m_edits.push_back({m_d.contentEnd(ps.back().value), 0, pair});
            return;
        }
        const std::size_t keyStart = m_d.offset(ps.front().key->start_mark);
        const std::string indent(
            m_d.text().substr(m_d.lineStart(keyStart), keyStart - m_d.lineStart(keyStart)));
        std::string block;
        if (m_frame == m_info.firstFrame) {
            block = indent + std::string(name) + ": " + value + "\n";
        } else {
            const auto [a, b] = twoKeys(defaultValue, value);
            block = indent + std::string(name) + ":\n" + indent + "  keys:\n" + indent + "    - " +
                    a + "\n" + indent + "    - " + b + "\n";
        }
        std::size_t at = m_d.nextLine(m_d.contentEnd(camera));
        if (at == m_d.text().size() && !m_d.text().empty() && m_d.text().back() != '\n')
            block = "\n" + block;
        m_edits.push_back({at, 0, block});
    }

    void addKey(yaml_node_t* keys, std::string_view name, const std::string& value) {
        if (keys->type != YAML_SEQUENCE_NODE)
            throw InputError(m_d.where(keys),
                             "camera." + std::string(name) + ".keys must be a list");
        const auto items = m_d.items(keys);
        const double t = double(m_frame) / m_info.fps;
        // Keys closer than a thousandth of a frame are the same key.
        const double eps = 1e-3 / m_info.fps;
        std::size_t at = items.size();
        for (std::size_t i = 0; i < items.size(); ++i) {
            const auto s = keySeconds(m_d, items[i], m_info.fps);
            if (!s)
                throw InputError(m_d.where(items[i]), "camera." + std::string(name) + ".keys[" +
                                                          std::to_string(i) +
                                                          "] has no t or frame");
            if (std::abs(*s - t) <= eps) {
                const std::size_t b = m_d.offset(items[i]->start_mark);
                m_edits.push_back({b, m_d.contentEnd(items[i]) - b, keyLine(value)});
                return;
            }
            if (*s > t) {
                at = i;
                break;
            }
        }
        if (!Document::isBlock(keys)) {
            if (items.empty())
                m_edits.push_back({m_d.offset(keys->start_mark) + 1, 0, keyLine(value)});
            else if (at == items.size())
                m_edits.push_back({m_d.contentEnd(items.back()), 0, ", " + keyLine(value)});
            else
                m_edits.push_back({m_d.offset(items[at]->start_mark), 0, keyLine(value) + ", "});
            return;
        }
        const yaml_node_t* model = at == items.size() ? items.back() : items[at];
        const std::size_t start = m_d.offset(model->start_mark), line = m_d.lineStart(start);
        const std::string prefix(m_d.text().substr(line, start - line));
        const std::size_t dash = prefix.find('-');
        if (dash == std::string::npos || prefix.find_first_not_of(" \t") != dash ||
            prefix.find_first_not_of(" \t", dash + 1) != std::string::npos)
            throw InputError(m_d.where(model),
                             "camera." + std::string(name) +
                                 ".keys: cannot tell the indentation of this key's line");
        if (at == items.size()) {
            std::string lineText = prefix + keyLine(value) + "\n";
            const std::size_t after = m_d.nextLine(m_d.contentEnd(items.back()));
            if (after == m_d.text().size() && m_d.text().back() != '\n') lineText = "\n" + lineText;
            m_edits.push_back({after, 0, lineText});
        } else {
            m_edits.push_back({line, 0, prefix + keyLine(value) + "\n"});
        }
    }

    void convertConstant(yaml_node_t* camera, const Document::Pair& p, std::string_view name,
                         const std::string& value) {
        yaml_node_t* v = p.value;
        if (Document::isBlock(v))
            throw InputError(m_d.where(v), "camera." + std::string(name) +
                                               ": a constant written over several lines cannot be "
                                               "turned into keys; write it on one line");
        const std::size_t b = m_d.offset(v->start_mark), e = m_d.contentEnd(v);
        if (m_frame == m_info.firstFrame) {
            m_edits.push_back({b, e - b, value});
            return;
        }
        const auto [first, second] = twoKeys(std::string(m_d.text().substr(b, e - b)), value);
        if (!Document::isBlock(camera)) {
            m_edits.push_back({b, e - b, "{keys: [" + first + ", " + second + "]}"});
            return;
        }
        // "name: CONST" becomes "name:\n  keys:\n    - A\n    - B", indented under the name.
        const std::size_t keyEnd = m_d.offset(p.key->end_mark);
        const std::size_t keyStart = m_d.offset(p.key->start_mark);
        const std::string indent(
            m_d.text().substr(m_d.lineStart(keyStart), keyStart - m_d.lineStart(keyStart)));
        if (indent.find_first_not_of(" \t") != std::string::npos)
            throw InputError(m_d.where(p.key), "camera." + std::string(name) +
                                                   ": cannot tell the indentation of this line");
        const std::size_t colon = m_d.text().find(':', keyEnd);
        m_edits.push_back({colon, e - colon,
                           ":\n" + indent + "  keys:\n" + indent + "    - " + first + "\n" +
                               indent + "    - " + second});
    }

    Document& m_d;
    const scene::ShowInfo& m_info;
    std::int64_t m_frame;
    std::vector<Edit> m_edits;
};

void collectKeyFrames(Document& d, yaml_node_t* n, double fps, std::vector<std::int64_t>& out) {
    if (!n) return;
    if (n->type == YAML_SEQUENCE_NODE)
        for (yaml_node_t* i : d.items(n)) collectKeyFrames(d, i, fps, out);
    if (n->type != YAML_MAPPING_NODE) return;
    for (const Document::Pair& p : d.pairs(n)) {
        if (d.scalar(p.key) == "keys" && p.value->type == YAML_SEQUENCE_NODE) {
            for (yaml_node_t* item : d.items(p.value))
                if (const auto s = keySeconds(d, item, fps)) out.push_back(std::llround(*s * fps));
        } else {
            collectKeyFrames(d, p.value, fps, out);
        }
    }
}

}  // namespace

std::string insertCameraKey(std::string_view text, const std::string& fileName,
                            const scene::ShowInfo& info, const CameraKey& key) {
    Document d(text, fileName);
    yaml_node_t* root = d.root();
    if (!root || root->type != YAML_MAPPING_NODE)
        throw InputError({fileName, 1, 1}, "a show file is a mapping of sections");
    yaml_node_t* camera = d.find(root, "camera").value;
    if (!camera)
        throw InputError(
            {fileName, 1, 1},
            "the show has no camera section to write a key into; add 'camera:' with a position");
    if (camera->type != YAML_MAPPING_NODE || d.pairs(camera).empty())
        throw InputError(d.where(camera), "camera must be a mapping with at least one key");

    CameraEditor editor(d, info, key.frame);
    editor.field(camera, "position", vec3Text(key.position), "[0, 0, 10]");
    if (d.find(camera, "look_at").value)
        editor.field(camera, "look_at", vec3Text(key.lookAt), "[0, 0, -1]");
    else
        editor.field(camera, "orientation", quatText(key.orientation), "{w: 1, x: 0, y: 0, z: 0}");

    std::vector<Edit>& edits = editor.edits();
    // Apply from the end of the text so that earlier offsets stay valid; at one offset, the
    // edit recorded first must end up first.
    std::stable_sort(edits.begin(), edits.end(),
                     [](const Edit& a, const Edit& b) { return a.offset > b.offset; });
    std::string out(text);
    for (const Edit& e : edits) out.replace(e.offset, e.length, e.text);
    return out;
}

std::vector<std::int64_t> keyFrames(std::string_view text, const std::string& fileName,
                                    double fps) {
    Document d(text, fileName);
    std::vector<std::int64_t> out;
    collectKeyFrames(d, d.root(), fps, out);
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
}

timeline::Show writeCameraKeyframe(const std::filesystem::path& file, const CameraKey& key) {
    return writeCameraKeyframes(file, {key});
}

timeline::Show writeCameraKeyframes(const std::filesystem::path& file, const std::vector<CameraKey>& keys) {
    const std::string text = readFile(file);
    const std::filesystem::path dir = file.parent_path().empty() ? "." : file.parent_path();
    const timeline::Show before = timeline::Show::parse(text, file.string(), dir);
    std::string edited = text;
    for (const CameraKey& key : keys) edited = insertCameraKey(edited, file.string(), before.info(), key);
    // The edit must give a valid show before it replaces the file.
    (void)timeline::Show::parse(edited, file.string() + " (with the new camera key)", dir);
    writeFileAtomically(file, edited);
    return timeline::Show::load(file);
}

}  // namespace dustdome::preview
