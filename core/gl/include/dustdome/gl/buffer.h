#pragma once
// RAII owners of GL objects (buffers, textures); each needs a current context.
#include <epoxy/gl.h>

#include <cstddef>
#include <span>
#include <utility>
#include <vector>

namespace dustdome::gl {

// A GL name deleted by Deleter on destruction; movable, not copyable.
template <void (*Delete)(GLuint)>
class Object {
public:
    Object() = default;
    explicit Object(GLuint id) : m_id(id) {}
    ~Object() { reset(); }
    Object(Object&& o) noexcept : m_id(std::exchange(o.m_id, 0)) {}
    Object& operator=(Object&& o) noexcept {
        if (this != &o) {
            reset();
            m_id = std::exchange(o.m_id, 0);
        }
        return *this;
    }
    Object(const Object&) = delete;
    Object& operator=(const Object&) = delete;
    GLuint id() const { return m_id; }
    void reset() {
        if (m_id) Delete(m_id);
        m_id = 0;
    }

private:
    GLuint m_id = 0;
};

namespace detail {
inline void deleteBuffer(GLuint id) { glDeleteBuffers(1, &id); }
inline void deleteTexture(GLuint id) { glDeleteTextures(1, &id); }
}  // namespace detail

using Texture = Object<detail::deleteTexture>;

// A shader storage buffer holding trivially copyable T.
class Buffer : public Object<detail::deleteBuffer> {
public:
    Buffer() = default;
    template <class T>
    static Buffer withData(std::span<const T> data, GLenum usage = GL_STATIC_DRAW) {
        GLuint id = 0;
        glCreateBuffers(1, &id);
        glNamedBufferData(id, GLsizeiptr(data.size_bytes()), data.data(), usage);
        return Buffer(id);
    }
    static Buffer ofSize(std::size_t bytes, GLenum usage = GL_DYNAMIC_READ) {
        GLuint id = 0;
        glCreateBuffers(1, &id);
        glNamedBufferData(id, GLsizeiptr(bytes), nullptr, usage);
        return Buffer(id);
    }
    template <class T>
    std::vector<T> read(std::size_t count) const {
        std::vector<T> out(count);
        glGetNamedBufferSubData(id(), 0, GLsizeiptr(count * sizeof(T)), out.data());
        return out;
    }
    void bindStorage(GLuint binding) const { glBindBufferBase(GL_SHADER_STORAGE_BUFFER, binding, id()); }

private:
    explicit Buffer(GLuint id) : Object(id) {}
};

}  // namespace dustdome::gl
