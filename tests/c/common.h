/* Helpers shared by the C tests: checked calls that print the library's message. */
#ifndef MT_TEST_COMMON_H
#define MT_TEST_COMMON_H

#include <stdio.h>
#include <stdlib.h>

#include "microtexture.h"

/* The last error of this thread, in a static buffer. */
static const char *last_error(void) {
    static char message[4096];
    if (mt_last_error(message, sizeof message) != MT_STATUS_OK) {
        return "(message longer than the test's buffer)";
    }
    return message;
}

/* Exits with the message when a call that must succeed fails. */
#define CHECK(call)                                                                     \
    do {                                                                                \
        mt_status check_status_ = (call);                                               \
        if (check_status_ != MT_STATUS_OK) {                                            \
            fprintf(stderr, "%s:%d: %s failed with status %u: %s\n", __FILE__, __LINE__, \
                    #call, (unsigned)check_status_, last_error());                      \
            exit(2);                                                                    \
        }                                                                               \
    } while (0)

static inline void *checked_malloc(size_t bytes) {
    void *memory = malloc(bytes);
    if (memory == NULL) {
        fprintf(stderr, "out of memory\n");
        exit(2);
    }
    return memory;
}

/* Writes `bytes` of `data` to OUT_DIR/TAG_WHAT.raw (for the harness to read), or exits. */
static inline void write_raw(const char *out_dir, const char *tag, const char *what, const void *data, size_t bytes) {
    char path[4096];
    snprintf(path, sizeof path, "%s/%s_%s.raw", out_dir, tag, what);
    FILE *file = fopen(path, "wb");
    if (file == NULL || fwrite(data, 1, bytes, file) != bytes || fclose(file) != 0) {
        fprintf(stderr, "cannot write %s\n", path);
        exit(2);
    }
}

/* Writes the vertices (TAG_vertices.raw) and triangles (TAG_triangles.raw) of `mesh`; returns
 * its counts. */
static inline mt_mesh_info write_mesh_raw(const mt_mesh *mesh, const char *out_dir, const char *tag) {
    mt_mesh_info info;
    CHECK(mt_mesh_get_info(mesh, &info));
    float *vertices = checked_malloc(3 * info.vertex_count * sizeof(float));
    uint32_t *triangles = checked_malloc(3 * info.triangle_count * sizeof(uint32_t));
    CHECK(mt_mesh_copy_vertices_mm(mesh, vertices, 3 * info.vertex_count));
    CHECK(mt_mesh_copy_triangles(mesh, triangles, 3 * info.triangle_count));
    write_raw(out_dir, tag, "vertices", vertices, 3 * info.vertex_count * sizeof(float));
    write_raw(out_dir, tag, "triangles", triangles, 3 * info.triangle_count * sizeof(uint32_t));
    free(vertices);
    free(triangles);
    return info;
}

#endif
