#include "yaml_document.h"

#include <map>
#include <memory>

#include <yaml.h>

namespace dustdome::timeline::yaml {

bool Node::IsDefined() const {
    return m_d != nullptr;
}
bool Node::IsNull() const {
    return m_d && m_d->kind == Kind::Null;
}
bool Node::IsScalar() const {
    return m_d && m_d->kind == Kind::Scalar;
}
bool Node::IsSequence() const {
    return m_d && m_d->kind == Kind::Sequence;
}
bool Node::IsMap() const {
    return m_d && m_d->kind == Kind::Map;
}

const std::string& Node::Scalar() const {
    static const std::string empty;
    return m_d && m_d->kind == Kind::Scalar ? m_d->scalar : empty;
}

Position Node::Mark() const {
    return m_d ? m_d->mark : Position{};
}

std::size_t Node::size() const {
    if (!m_d) return 0;
    return m_d->kind == Kind::Sequence ? m_d->items.size()
           : m_d->kind == Kind::Map    ? m_d->pairs.size()
                                       : 0;
}

Node Node::operator[](std::size_t i) const {
    if (!IsSequence() || i >= m_d->items.size()) return Node();
    return m_d->items[i];
}

Node Node::operator[](std::string_view key) const {
    if (!IsMap()) return Node();
    for (const auto& [k, v] : m_d->pairs)
        if (k.IsScalar() && k.Scalar() == key) return v;
    return Node();
}

const std::pair<Node, Node>* Node::begin() const {
    return IsMap() ? m_d->pairs.data() : nullptr;
}
const std::pair<Node, Node>* Node::end() const {
    return IsMap() ? m_d->pairs.data() + m_d->pairs.size() : nullptr;
}

namespace {
Position toPosition(const yaml_mark_t& m) {
    return Position{static_cast<int>(m.index), static_cast<int>(m.line),
                    static_cast<int>(m.column)};
}

// YAML 1.2 core schema nulls: an empty plain scalar, ~, null, Null, NULL.
bool isNull(const yaml_event_t& e) {
    if (e.data.scalar.style != YAML_PLAIN_SCALAR_STYLE) return false;
    const std::string_view v(reinterpret_cast<const char*>(e.data.scalar.value),
                             e.data.scalar.length);
    return v.empty() || v == "~" || v == "null" || v == "Null" || v == "NULL";
}
}  // namespace

Document::Document(std::string_view text) {
    yaml_parser_t parser;
    yaml_parser_initialize(&parser);
    std::unique_ptr<yaml_parser_t, void (*)(yaml_parser_t*)> guard(&parser, yaml_parser_delete);
    yaml_parser_set_input_string(&parser, reinterpret_cast<const unsigned char*>(text.data()),
                                 text.size());
    struct Open {
        NodeData* node;
        bool haveKey = false;  // maps: a key is waiting for its value
        Node key;
    };
    std::vector<Open> stack;
    std::map<std::string, const NodeData*> anchors;
    bool done = false;
    std::size_t expandedTotal = 0;  // the document's nodes, every alias counted as its tree

    auto attach = [&](const NodeData* d, const yaml_mark_t& at) {
        const Node n(d);
        expandedTotal += d->expanded;
        if (expandedTotal > k_maxExpandedNodes)
            throw ParseError{toPosition(at), "the document has more than " +
                                                 std::to_string(k_maxExpandedNodes) +
                                                 " nodes, its aliases expanded (a show of "
                                                 "180,000 keys has about that many)"};
        if (stack.empty()) {
            if (!m_root) m_root = n;
            return;
        }
        Open& top = stack.back();
        top.node->expanded += d->expanded;
        if (top.node->kind == Kind::Sequence) {
            top.node->items.push_back(n);
        } else if (!top.haveKey) {
            top.key = n;
            top.haveKey = true;
        } else {
            top.node->pairs.emplace_back(top.key, n);
            top.haveKey = false;
        }
    };
    auto anchor = [&](const yaml_char_t* name, const NodeData* d) {
        if (name) anchors[reinterpret_cast<const char*>(name)] = d;
    };

    while (!done) {
        yaml_event_t e;
        if (!yaml_parser_parse(&parser, &e)) {
            std::string msg = parser.problem ? parser.problem : "invalid YAML";
            if (parser.context)
                msg += std::string(" (") + parser.context + " that starts at line " +
                       std::to_string(parser.context_mark.line + 1) + ")";
            throw ParseError{toPosition(parser.problem_mark), msg};
        }
        std::unique_ptr<yaml_event_t, void (*)(yaml_event_t*)> eventGuard(&e, yaml_event_delete);
        switch (e.type) {
            case YAML_SCALAR_EVENT: {
                NodeData& d = m_nodes.emplace_back();
                d.mark = toPosition(e.start_mark);
                if (isNull(e)) {
                    d.kind = Kind::Null;
                } else {
                    d.kind = Kind::Scalar;
                    d.scalar.assign(reinterpret_cast<const char*>(e.data.scalar.value),
                                    e.data.scalar.length);
                }
                anchor(e.data.scalar.anchor, &d);
                attach(&d, e.start_mark);
                break;
            }
            case YAML_SEQUENCE_START_EVENT:
            case YAML_MAPPING_START_EVENT: {
                if (stack.size() >= k_maxDepth)
                    throw ParseError{toPosition(e.start_mark), "lists and maps nest deeper than " +
                                                                   std::to_string(k_maxDepth) +
                                                                   " levels"};
                NodeData& d = m_nodes.emplace_back();
                d.mark = toPosition(e.start_mark);
                d.kind = e.type == YAML_SEQUENCE_START_EVENT ? Kind::Sequence : Kind::Map;
                anchor(e.type == YAML_SEQUENCE_START_EVENT ? e.data.sequence_start.anchor
                                                           : e.data.mapping_start.anchor,
                       &d);
                attach(&d, e.start_mark);
                stack.push_back({&d});
                break;
            }
            case YAML_SEQUENCE_END_EVENT:
            case YAML_MAPPING_END_EVENT: {
                // The finished node's size joins its parent's, which counted it as 1 when it
                // started (the total counted each of its children as they came).
                const std::size_t size = stack.back().node->expanded;
                stack.pop_back();
                if (!stack.empty()) stack.back().node->expanded += size - 1;
                break;
            }
            case YAML_ALIAS_EVENT: {
                const auto it = anchors.find(reinterpret_cast<const char*>(e.data.alias.anchor));
                if (it == anchors.end())
                    throw ParseError{toPosition(e.start_mark),
                                     std::string("unknown alias '*") +
                                         reinterpret_cast<const char*>(e.data.alias.anchor) + "'"};
                for (const Open& o : stack)
                    if (o.node == it->second)  // a tree containing itself has no end
                        throw ParseError{toPosition(e.start_mark),
                                         std::string("alias '*") +
                                             reinterpret_cast<const char*>(e.data.alias.anchor) +
                                             "' names a node that contains it"};
                attach(it->second, e.start_mark);
                break;
            }
            case YAML_DOCUMENT_END_EVENT:
                done = true;
                break;  // only the first document
            case YAML_STREAM_END_EVENT:
                done = true;
                break;
            default:
                break;
        }
    }
}

}  // namespace dustdome::timeline::yaml
