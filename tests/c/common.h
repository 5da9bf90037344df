/* Helpers shared by the C tests: checked calls that print the library's message. */
#ifndef MT_TEST_COMMON_H
#define MT_TEST_COMMON_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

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

/* Reads RAW_DIR/led_K.raw for K < count (8-bit samples, width × channels a row, rows packed)
 * into images whose rows are padded, to test the stride; free with free_raw_images. */
static inline mt_image *read_raw_images(const char *raw_dir, size_t width, size_t height, size_t channels,
                                        size_t count) {
    const size_t padding = 13, row_bytes = width * channels, stride = row_bytes + padding;
    mt_image *images = checked_malloc(count * sizeof *images);
    char path[4096];
    for (size_t k = 0; k < count; ++k) {
        unsigned char *pixels = checked_malloc(stride * height);
        memset(pixels, 0xAB, stride * height);
        snprintf(path, sizeof path, "%s/led_%zu.raw", raw_dir, k);
        FILE *file = fopen(path, "rb");
        for (size_t row = 0; row < height; ++row) {
            if (file == NULL || fread(pixels + row * stride, 1, row_bytes, file) != row_bytes) {
                fprintf(stderr, "cannot read %s\n", path);
                exit(2);
            }
        }
        fclose(file);
        images[k] = (mt_image){.pixels = pixels, .width = width, .height = height,
                               .stride_bytes = stride, .pixel_type = MT_PIXEL_TYPE_U8,
                               .channels = channels};
    }
    return images;
}

static inline void free_raw_images(mt_image *images, size_t count) {
    for (size_t k = 0; k < count; ++k) {
        free((void *)images[k].pixels);
    }
    free(images);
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
