# nothing but comments
# message: found an empty file
