/*
 * jet_version.h - the version of the interface between the jetshape runtime
 * and the C the generator writes (types, macros and functions the generated
 * files use).
 *
 * Every generated header that uses the runtime checks it with #error, so a
 * table generated for another runtime fails to compile instead of linking
 * into code that reads it differently. The generator reads this number from
 * this file and records it in manifest.json ("runtime_version"). Raise it
 * whenever a change of the runtime means the generated files must change.
 */
#ifndef JET_VERSION_H
#define JET_VERSION_H

#ifdef __cplusplus
extern "C" {
#endif

#define JETSHAPE_RUNTIME_VERSION 4

#ifdef __cplusplus
}
#endif

#endif /* JET_VERSION_H */
