/* A material library through the C API: creates one in OUT_DIR, adds the shipped sample's scan
 * and two rendered ones (sandpaper, FDM) with names, materials, tags, notes and a sample's date,
 * lists the records (printed, thumbnails written as PNG), searches like the sample's folder and
 * like its record's texture, exports CSV and JSON, removes a record, and checks every misuse —
 * NULLs, bad entry fields and search options, unknown names and indexes, short buffers, a
 * truncated copy of the library file and a text file. The harness compares what it prints and
 * writes with the Rust API on the same library file.
 *
 * Printed lines are tab-separated: `record`, `match`, `texture` (see print_* below).
 *
 * usage: library OUT_DIR TWILL_DIR SAND_DIR FDM_DIR */
#include <string.h>

#include "expect.h"

static void print_record(const mt_library_records *records, size_t index, const char *out_dir) {
    mt_library_record r;
    CHECK(mt_library_records_get(records, index, &r));
    printf("record\t%lld\t%s\t%s\t", (long long)r.id, r.name, r.material);
    for (size_t t = 0; t < r.tag_count; ++t) {
        printf("%s%s", t > 0 ? "|" : "", r.tags[t]);
    }
    printf("\t%s\t%s\t%s\t%s\t%s\t%zu\t%zu\t%.17g", r.notes, r.sample == NULL ? "-" : r.sample,
           r.date == NULL ? "-" : r.date, r.folder, r.content_hash, r.width, r.height, r.pixel_size_mm);
    printf("\t%.17g\t%.17g\t%.17g\t%.17g\t%.17g\t%.17g\t%.17g\t%.17g\t%.17g\t%.17g\t%.17g\t%zu\n", r.sa_um,
           r.sq_um, r.ssk, r.sku, r.sz_um, r.sdq, r.sal_mm, r.str, r.dominant_period_mm, r.lay_direction_deg,
           r.psd_slope, r.thumbnail_png_bytes);
    /* The record's JSON, on its own line for the harness to parse. */
    printf("json\t%s\n", r.json);
    uint8_t *png = checked_malloc(r.thumbnail_png_bytes);
    CHECK(mt_library_records_copy_thumbnail_png(records, index, png, r.thumbnail_png_bytes));
    char tag[64];
    snprintf(tag, sizeof tag, "%lld", (long long)r.id);
    write_raw(out_dir, "thumbnail", tag, png, r.thumbnail_png_bytes);
    if (r.thumbnail_png_bytes > 0) {
        EXPECT(mt_library_records_copy_thumbnail_png(records, index, png, r.thumbnail_png_bytes - 1),
               MT_STATUS_BUFFER_TOO_SMALL, "needs");
    }
    free(png);
}

static void print_matches(const mt_library_matches *matches, const char *how) {
    size_t count = 0;
    CHECK(mt_library_matches_count(matches, &count));
    for (size_t i = 0; i < count; ++i) {
        mt_library_match m;
        CHECK(mt_library_matches_get(matches, i, &m));
        printf("match\t%s\t%zu\t%lld\t%s\t%s\t%.17g\t%.17g\t%.17g\t", how, i, (long long)m.id, m.name, m.material,
               m.distance, m.geometry_distance, m.colour_distance);
        for (size_t r = 0; r < m.reason_count; ++r) {
            printf("%s%s", r > 0 ? "|" : "", m.reasons[r]);
        }
        printf("\n");
    }
    mt_library_match m;
    EXPECT(mt_library_matches_get(matches, count, &m), MT_STATUS_INVALID_ARGUMENT, "matches");
}

/* Writes the first `bytes` bytes of the file `from` to `to`. */
static void copy_prefix(const char *from, const char *to, long bytes) {
    FILE *in = fopen(from, "rb");
    char *data = checked_malloc((size_t)bytes);
    if (in == NULL || fread(data, 1, (size_t)bytes, in) != (size_t)bytes || fclose(in) != 0) {
        fprintf(stderr, "cannot read %s\n", from);
        exit(2);
    }
    FILE *out = fopen(to, "wb");
    if (out == NULL || fwrite(data, 1, (size_t)bytes, out) != (size_t)bytes || fclose(out) != 0) {
        fprintf(stderr, "cannot write %s\n", to);
        exit(2);
    }
    free(data);
}

static long file_size(const char *path) {
    FILE *file = fopen(path, "rb");
    if (file == NULL || fseek(file, 0, SEEK_END) != 0) {
        fprintf(stderr, "cannot read %s\n", path);
        exit(2);
    }
    long size = ftell(file);
    fclose(file);
    return size;
}

int main(int argc, char **argv) {
    if (argc != 5) {
        fprintf(stderr, "usage: %s OUT_DIR TWILL_DIR SAND_DIR FDM_DIR\n", argv[0]);
        return 2;
    }
    const char *out_dir = argv[1];
    char db[4096], path[4096];
    snprintf(db, sizeof db, "%s/swatches.mtlib", out_dir);

    mt_library *library = NULL;
    CHECK(mt_library_create(db, &library));
    mt_library *never = NULL;
    EXPECT(mt_library_create(db, &never), MT_STATUS_LIBRARY, "exists already");

    const char *twill_tags[] = {"woven", "cotton"};
    mt_library_entry twill = {NULL, "khaki twill", twill_tags, 2, NULL, "T1", "2026-03-01"};
    mt_library_entry sand = {"P120", "sandpaper", NULL, 0, "aluminium oxide", NULL, NULL};
    mt_library_entry fdm = {NULL, "PLA print", NULL, 0, NULL, NULL, NULL};
    mt_library_added added;
    CHECK(mt_library_add(library, argv[2], &twill, &added));
    printf("added\t%s\t%lld\t%u\n", argv[2], (long long)added.id, (unsigned)added.relinked);
    CHECK(mt_library_add(library, argv[3], &sand, &added));
    printf("added\t%s\t%lld\t%u\n", argv[3], (long long)added.id, (unsigned)added.relinked);
    CHECK(mt_library_add(library, argv[4], &fdm, &added));
    printf("added\t%s\t%lld\t%u\n", argv[4], (long long)added.id, (unsigned)added.relinked);
    size_t count = 0;
    CHECK(mt_library_count(library, &count));
    EXPECT_TRUE(count == 3);

    /* Misuse of adding. */
    mt_library_added unwritten = {-7, 9};
    mt_library_entry again = {"sand again", "sandpaper", NULL, 0, NULL, NULL, NULL};
    EXPECT(mt_library_add(library, argv[3], &again, &unwritten), MT_STATUS_LIBRARY,
           "in the library already, as record `P120`");
    EXPECT(mt_library_add(NULL, argv[3], &again, &unwritten), MT_STATUS_NULL_ARGUMENT, "`library` is NULL");
    EXPECT(mt_library_add(library, NULL, &again, &unwritten), MT_STATUS_NULL_ARGUMENT, "`folder` is NULL");
    EXPECT(mt_library_add(library, argv[3], NULL, &unwritten), MT_STATUS_NULL_ARGUMENT, "`entry` is NULL");
    EXPECT(mt_library_add(library, argv[3], &again, NULL), MT_STATUS_NULL_ARGUMENT, "`out_added` is NULL");
    EXPECT(mt_library_add(library, "/nonexistent/scan", &again, &unwritten), MT_STATUS_IO, "/nonexistent/scan");
    mt_library_entry bad = again;
    bad.material = NULL;
    EXPECT(mt_library_add(library, argv[3], &bad, &unwritten), MT_STATUS_NULL_ARGUMENT, "`entry.material` is NULL");
    bad = again;
    bad.material = " ";
    EXPECT(mt_library_add(library, argv[3], &bad, &unwritten), MT_STATUS_PARAMETER, "`entry.material`: ` `");
    bad = again;
    bad.tag_count = 2;
    EXPECT(mt_library_add(library, argv[3], &bad, &unwritten), MT_STATUS_NULL_ARGUMENT, "`entry.tags` is NULL");
    const char *bad_tags[] = {"fine", NULL};
    bad.tags = bad_tags;
    EXPECT(mt_library_add(library, argv[3], &bad, &unwritten), MT_STATUS_NULL_ARGUMENT, "`entry.tags[1]` is NULL");
    const char *empty_tags[] = {"fine", ""};
    bad.tags = empty_tags;
    EXPECT(mt_library_add(library, argv[3], &bad, &unwritten), MT_STATUS_PARAMETER, "`entry.tags`: ``");
    bad = again;
    bad.sample = "T1";
    EXPECT(mt_library_add(library, argv[3], &bad, &unwritten), MT_STATUS_PARAMETER,
           "`entry.sample` is set without `entry.date`");
    bad.date = "2026-02-30";
    EXPECT(mt_library_add(library, argv[3], &bad, &unwritten), MT_STATUS_PARAMETER,
           "`entry.date`: `2026-02-30`: expected a day as YYYY-MM-DD");
    EXPECT_TRUE(unwritten.id == -7 && unwritten.relinked == 9);

    /* Every record, by name. */
    mt_library_records *records = NULL;
    CHECK(mt_library_list(library, &records));
    CHECK(mt_library_records_count(records, &count));
    EXPECT_TRUE(count == 3);
    size_t twill_index = count;
    for (size_t i = 0; i < count; ++i) {
        print_record(records, i, out_dir);
        mt_library_record r;
        CHECK(mt_library_records_get(records, i, &r));
        if (strcmp(r.material, "khaki twill") == 0) {
            twill_index = i;
        }
    }
    mt_library_record r;
    EXPECT(mt_library_records_get(records, count, &r), MT_STATUS_INVALID_ARGUMENT,
           "`index` is 3, but there are 3 records");
    EXPECT(mt_library_records_get(NULL, 0, &r), MT_STATUS_NULL_ARGUMENT, "`records` is NULL");
    EXPECT(mt_library_records_get(records, 0, NULL), MT_STATUS_NULL_ARGUMENT, "`out_record` is NULL");
    uint8_t byte;
    EXPECT(mt_library_records_copy_thumbnail_png(records, 0, NULL, 1), MT_STATUS_NULL_ARGUMENT, "`buffer` is NULL");
    EXPECT(mt_library_records_copy_thumbnail_png(records, 9, &byte, 1), MT_STATUS_INVALID_ARGUMENT, "`index` is 9");

    /* The twill record's texture: what its folder holds. */
    mt_texture *texture = NULL;
    CHECK(mt_library_records_open_texture(records, twill_index, &texture));
    mt_texture_info info;
    CHECK(mt_texture_get_info(texture, &info));
    printf("texture\t%zu\t%zu\t%.17g\t%.17g\t%.17g\n", info.width, info.height, info.pixel_size_mm,
           info.height_min_mm, info.height_max_mm);

    /* Searches like the sample's folder and like its texture: the record itself left out. */
    mt_search_options options = mt_search_options_default();
    EXPECT_TRUE(options.k == 5 && options.colour_weight == 0.1);
    options.k = 2;
    mt_library_matches *matches = NULL;
    CHECK(mt_library_search_folder(library, argv[2], &options, &matches));
    print_matches(matches, "folder");
    mt_library_matches_free(matches);
    CHECK(mt_library_search_texture(library, texture, &options, &matches));
    print_matches(matches, "texture");
    mt_library_matches_free(matches);
    options.k = 9;
    options.colour_weight = 0.0;
    CHECK(mt_library_search_folder(library, argv[3], &options, &matches));
    print_matches(matches, "geometry");
    mt_library_matches_free(matches);

    /* Misuse of searching. */
    mt_library_matches *no_matches = NULL;
    options = mt_search_options_default();
    options.k = 0;
    EXPECT(mt_library_search_texture(library, texture, &options, &no_matches), MT_STATUS_PARAMETER,
           "`options.k`: 0 matches");
    options = mt_search_options_default();
    options.colour_weight = -1.0;
    EXPECT(mt_library_search_folder(library, argv[2], &options, &no_matches), MT_STATUS_PARAMETER,
           "`options.colour_weight`: -1: expected a finite number");
    options = mt_search_options_default();
    options.parameter_weight = options.spectrum_weight = options.lay_weight = options.colour_weight = 0.0;
    EXPECT(mt_library_search_folder(library, argv[2], &options, &no_matches), MT_STATUS_PARAMETER,
           "`options` (its four weights): all four are 0");
    options = mt_search_options_default();
    EXPECT(mt_library_search_texture(library, NULL, &options, &no_matches), MT_STATUS_NULL_ARGUMENT,
           "`texture` is NULL");
    EXPECT(mt_library_search_folder(library, argv[2], NULL, &no_matches), MT_STATUS_NULL_ARGUMENT,
           "`options` is NULL");
    EXPECT(mt_library_search_folder(NULL, argv[2], &options, &no_matches), MT_STATUS_NULL_ARGUMENT,
           "`library` is NULL");
    EXPECT(mt_library_search_folder(library, "/nonexistent/scan", &options, &no_matches), MT_STATUS_IO,
           "/nonexistent/scan");
    EXPECT(mt_library_matches_count(NULL, &count), MT_STATUS_NULL_ARGUMENT, "`matches` is NULL");
    EXPECT_TRUE(no_matches == NULL);
    mt_texture_free(texture);
    mt_library_records_free(records);

    /* Export, as microtexture library export. */
    snprintf(path, sizeof path, "%s/records.csv", out_dir);
    CHECK(mt_library_export(library, path, MT_LIBRARY_FORMAT_CSV, 0));
    EXPECT(mt_library_export(library, path, MT_LIBRARY_FORMAT_CSV, 0), MT_STATUS_OUTPUT_EXISTS, "already exists");
    CHECK(mt_library_export(library, path, MT_LIBRARY_FORMAT_CSV, 1));
    EXPECT(mt_library_export(library, path, MT_LIBRARY_FORMAT_CSV, 2), MT_STATUS_INVALID_ARGUMENT, "`replace` is 2");
    EXPECT(mt_library_export(library, path, 7, 1), MT_STATUS_INVALID_ARGUMENT,
           "`format` is 7: expected MT_LIBRARY_FORMAT_CSV (0) or MT_LIBRARY_FORMAT_JSON (1)");
    snprintf(path, sizeof path, "%s/records.json", out_dir);
    CHECK(mt_library_export(library, path, MT_LIBRARY_FORMAT_JSON, 0));

    /* One record by name; removing one. */
    CHECK(mt_library_find(library, "P120", &records));
    CHECK(mt_library_records_count(records, &count));
    EXPECT_TRUE(count == 1);
    CHECK(mt_library_records_get(records, 0, &r));
    EXPECT_TRUE(strcmp(r.notes, "aluminium oxide") == 0 && r.sample == NULL && r.date == NULL && r.tag_count == 0 &&
                r.tags == NULL);
    mt_library_records_free(records);
    CHECK(mt_library_remove(library, "P120"));
    CHECK(mt_library_count(library, &count));
    EXPECT_TRUE(count == 2);
    mt_library_records *none = NULL;
    EXPECT(mt_library_find(library, "P120", &none), MT_STATUS_LIBRARY, "no record named `P120`");
    EXPECT(mt_library_remove(library, "P120"), MT_STATUS_LIBRARY, "no record named `P120`");
    EXPECT(mt_library_find(library, NULL, &none), MT_STATUS_NULL_ARGUMENT, "`name` is NULL");
    EXPECT(mt_library_list(library, NULL), MT_STATUS_NULL_ARGUMENT, "`out_records` is NULL");
    EXPECT(mt_library_count(NULL, &count), MT_STATUS_NULL_ARGUMENT, "`library` is NULL");
    EXPECT_TRUE(none == NULL);
    mt_library_free(library);
    mt_library_free(NULL);
    mt_library_records_free(NULL);
    mt_library_matches_free(NULL);

    /* Files that are no library: each refused naming it. */
    EXPECT(mt_library_open(NULL, &never), MT_STATUS_NULL_ARGUMENT, "`path` is NULL");
    EXPECT(mt_library_open(db, NULL), MT_STATUS_NULL_ARGUMENT, "`out_library` is NULL");
    EXPECT(mt_library_open("/nonexistent/swatches.mtlib", &never), MT_STATUS_IO, "/nonexistent/swatches.mtlib");
    snprintf(path, sizeof path, "%s/cut.mtlib", out_dir);
    copy_prefix(db, path, file_size(db) / 2);
    EXPECT(mt_library_open(path, &never), MT_STATUS_FORMAT, "cut.mtlib");
    EXPECT(mt_library_open(path, &never), MT_STATUS_FORMAT, "truncated");
    snprintf(path, sizeof path, "%s/notes.mtlib", out_dir);
    FILE *notes = fopen(path, "wb");
    if (notes == NULL || fputs("swatches: denim, felt, P120 sandpaper\n", notes) < 0 || fclose(notes) != 0) {
        fprintf(stderr, "cannot write %s\n", path);
        return 2;
    }
    EXPECT(mt_library_open(path, &never), MT_STATUS_FORMAT, "notes.mtlib");
    EXPECT_TRUE(never == NULL);
    /* The library itself reopens with its two records. */
    CHECK(mt_library_open(db, &library));
    CHECK(mt_library_count(library, &count));
    EXPECT_TRUE(count == 2);
    mt_library_free(library);

    printf("library: %d checks, %d failures\n", checks, failures);
    return failures == 0 ? 0 : 1;
}
