// Constants shared by every dustdome shader.
const float PI = 3.14159265358979323846;
const float INV_FOUR_PI = 0.07957747154594767;  // 1 / (4π), the isotropic phase function
