# The knee example's run contract (knee_flexion --help, "Exit status"): a run that cannot be right
# never exits 0. Each refused run prints one error line on stderr and exits with its code: 1 bad
# input, 3 an output that cannot be written; a run that cannot write its table does not name it as
# written.
file(REMOVE_RECURSE ${OUT})
file(MAKE_DIRECTORY ${OUT})

function(expect code pattern)
  execute_process(COMMAND ${KNEE} --out ${OUT}/run ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL code)
    message(FATAL_ERROR "knee_flexion ${ARGN}: expected exit code ${code}, got ${rc}\n${out}\n${err}")
  endif()
  string(STRIP "${err}" line)
  if(NOT line MATCHES "${pattern}" OR line MATCHES "\n")
    message(FATAL_ERROR "knee_flexion ${ARGN}: expected one error line matching '${pattern}', got:\n${err}")
  endif()
  if(out MATCHES "\ntable  ")
    message(FATAL_ERROR "knee_flexion ${ARGN}: the summary names a table that was not written:\n${out}")
  endif()
  message(STATUS "knee_flexion ${ARGN}: exit ${rc}, '${line}'")
endfunction()

# dt: above the stable step, longer than the run, more steps than can be counted
expect(1 "dt 1 s is above the stable step [0-9.e-]+ s of semi-implicit" --dt 1 --duration 3)
expect(1 "dt 0.002 s is above the stable step .*--any-dt" --integrator explicit-euler --dt 2e-3)
expect(1 "dt 4 s is longer than the duration 3 s" --dt 4 --duration 3)
expect(1 "3e\\+300 steps, more than a run counts" --dt 1e-300)
# the duration: negative, not finite
expect(1 "--duration needs a positive time, not '-1'" --duration -1)
expect(1 "--duration needs a positive time, not 'nan'" --duration nan)
expect(1 "--duration needs a positive time, not 'inf'" --duration inf)
# input that is not a manifest: a folder without one, a device
expect(1 "manifest.txt: cannot open for reading" --input ${OUT})
expect(1 "/dev/zero: is not a regular file" --input /dev/zero)
# outputs that cannot be written: a folder where the table goes, an output folder under a file
file(MAKE_DIRECTORY ${OUT}/run/knee_flexion.csv)
expect(3 "knee_flexion.csv: cannot open for writing" --duration 0.05)
file(REMOVE_RECURSE ${OUT}/run)
file(WRITE ${OUT}/run "a file, not a folder")
expect(3 "cannot create the output folder" --duration 0.05)
file(REMOVE ${OUT}/run)

# --track and --knee-path both move the knee; a bad contraction model or track is named
expect(1 "--track and --knee-path both move the knee" --track "0:0,1:30" --knee-path "0:0,1:30")
expect(1 "--contraction takes linear, hill, not 'spring'" --contraction spring)
expect(1 "--track needs knots TIME:ANGLE" --track "0:0,1")

# a whole run writes the motion for OpenSim: its header and a column per joint and muscle
execute_process(COMMAND ${KNEE} --out ${OUT}/motion --duration 0.05 --max-frames 2 RESULT_VARIABLE rc
                OUTPUT_VARIABLE out ERROR_QUIET)
if(NOT rc EQUAL 0 OR NOT out MATCHES "\nmotion     [^\n]*knee_flexion.mot")
  message(FATAL_ERROR "knee_flexion --duration 0.05: exit ${rc}, no motion named:\n${out}")
endif()
file(STRINGS ${OUT}/motion/knee_flexion.mot mot)
list(GET mot 0 name)
list(GET mot 4 degrees)
list(GET mot 5 end)
list(GET mot 6 labels)
if(NOT name STREQUAL "knee_flexion" OR NOT degrees STREQUAL "inDegrees=yes" OR NOT end STREQUAL "endheader"
   OR NOT labels MATCHES "^time\tknee\t.*biceps_femoris_long_force\t.*vastus_intermedius_activation$")
  message(FATAL_ERROR "knee_flexion.mot: not OpenSim's header and columns:\n${mot}")
endif()

# --help documents the codes
execute_process(COMMAND ${KNEE} --help RESULT_VARIABLE rc OUTPUT_VARIABLE help)
foreach(line "0  the run finished" "1  bad input" "2  unstable" "3  an output could not be written")
  if(NOT help MATCHES "${line}")
    message(FATAL_ERROR "--help does not say '${line}':\n${help}")
  endif()
endforeach()
