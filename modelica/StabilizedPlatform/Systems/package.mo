within StabilizedPlatform;
package Systems "Exportable systems (each with an experiment annotation)"
end Systems;
