hog = []
while True:
    hog.append(bytearray(64 * 2**20))
@@CORRECT@@
